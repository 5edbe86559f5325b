"""The gesture gallery (the paper's Figure 2): objects, one cheap pair, saved panels."""
import numpy as np
import pandas as pd
import pytest

from dyngrasp import config
from dyngrasp.sim import gestures
from dyngrasp.studies import hand_study as hs
from dyngrasp.sim.gestures import gesture_label
from dyngrasp.sim.objects import shape_extents
from dyngrasp.sim.render import load_panels
from dyngrasp.datasets.dataset import GenConfig

PAIR = ("power", "box")


@pytest.fixture(scope="module")
def cfg():
    return GenConfig.from_params(config.load_params(), "grasp")


@pytest.fixture(scope="module")
def one_pair(cfg):
    return hs.gesture_gallery(cfg, seed=0, tries=2, n_workers=0, progress=False, pairs=[PAIR])


def test_gallery_objects_cover_gestures_and_shapes():
    assert set(hs.GALLERY_OBJECTS) == set(gestures.GESTURES)
    for g in gestures.GESTURES:
        assert set(hs.GALLERY_OBJECTS[g]) == {"box", "sphere", "cylinder"}
    assert len(hs.GALLERY_PAIRS) == 9


def test_rule_labels_of_gallery_objects():
    label = {(g, s): gesture_label(shape_extents(s, hs.GALLERY_OBJECTS[g][s])) for g, s in hs.GALLERY_PAIRS}
    assert label["medium_wrap", "cylinder"] == "medium_wrap"
    assert label["medium_wrap", "box"] == "medium_wrap"
    assert label["medium_wrap", "sphere"] == "power"  # a sphere is never rod-shaped
    assert label["power", "box"] == "power"
    assert label["precision", "box"] == "precision"
    # the built meshes agree with the sizes, and rods lie on the table
    rod = hs.gallery_object("medium_wrap", "cylinder")
    assert gesture_label(rod.extents) == "medium_wrap"
    assert rod.height == pytest.approx(0.03, abs=1e-3)
    assert hs.gallery_object("precision", "box").mass == pytest.approx(hs.GALLERY_DENSITY * 0.03 ** 3, rel=1e-6)


def test_px_per_m():
    # 45 deg fovy, 1 m away, 100 px high: the view is 2 tan(22.5 deg) m high
    import mujoco

    from dyngrasp.sim.render import px_per_m
    m = mujoco.MjModel.from_xml_string("<mujoco><visual><global fovy='45'/></visual><worldbody/></mujoco>")
    assert px_per_m(m, 1.0, 100) == pytest.approx(100 / (2 * np.tan(np.deg2rad(22.5))))


def test_one_pair_row(one_pair):
    assert len(one_pair) == 1
    row = one_pair.iloc[0]
    for c in ("gesture", "shape", "sizes", "rule_gesture", "tries_used", "success", "Q", "lifted",
              "x", "y", "z", "psi", "theta", "dphi", "q", "px_per_m"):
        assert c in one_pair.columns, c
    assert (row.gesture, row["shape"]) == PAIR
    assert row.rule_gesture == "power"
    assert 1 <= row.tries_used <= 2
    assert row.success or row.tries_used == 2
    assert abs(row.dphi) <= hs.PLAUSIBLE["dphi"]
    assert row.px_per_m > 0


def test_one_pair_independent_of_workers(cfg, one_pair):
    two = hs.gesture_gallery(cfg, seed=0, tries=2, n_workers=2, progress=False, pairs=[PAIR])
    pd.testing.assert_frame_equal(one_pair, two)


def test_frames_replay_and_save_round_trip(cfg, one_pair, tmp_path):
    row = one_pair.iloc[0]
    r, img = hs.gallery_frames(cfg, 0, row)
    assert bool(r.success) == bool(row.success) and r.Q == pytest.approx(row.Q)
    assert img.shape == (*hs.GALLERY_CAMERA["size"], 3) and img.dtype == np.uint8
    hs.save_gallery(one_pair, [img], tmp_path / "gallery")
    panels = load_panels(tmp_path / "gallery")
    assert list(panels) == ["power_box"]
    back, meta = panels["power_box"]
    np.testing.assert_array_equal(back, img)
    assert meta["gesture"] == "power" and meta["shape"] == "box" and meta["rule_gesture"] == "power"
    assert meta["success"] is bool(row.success) and meta["tries_used"] == int(row.tries_used)
    assert meta["sizes"] == {"x": 0.06, "y": 0.06, "z": 0.05}
    assert meta["px_per_m"] == pytest.approx(row.px_per_m)
