import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from dyngrasp.datasets import dataset
from dyngrasp.learn import inputs
from dyngrasp.sim import actions
from dyngrasp.sim import gestures

TINY = dict(kind="grasp", n_objects=5, grasps_per_object=2, objects_per_shard=2, seed=3,
            settle_s=0.2)


def _checksums(out: Path):
    return [s["sha256"] for s in json.loads((out / "manifest.json").read_text())["shards"]]


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("ref") / "grasps"
    dataset.generate(dataset.GenConfig(**TINY), out, n_workers=0, progress=False)
    return out


def test_rows_and_columns(reference):
    df = dataset.load(reference)
    assert len(df) == 10
    assert list(df["sample"]) == list(range(10))
    for col in ("depth", "x", "y", "z", "psi", "theta", "phi", "q", "gesture", "Q", "success",
                "object_type", "object_params", "friction_scale", "mass_scale", "actuator_scale",
                "depth_noise_m", "seed", "failure"):
        assert col in df
    assert inputs.depth_images(df).shape == (10, 24, 32)
    assert df["Q"].between(-1, 1).all()
    assert (df["success"] == (df["failure"] == "")).all()
    man = json.loads((reference / "manifest.json").read_text())
    assert man["n_rows"] == 10 and len(man["shards"]) == 3 and dataset.verify(reference)


def test_worker_count_independence(reference, tmp_path):
    out = tmp_path / "grasps"
    dataset.generate(dataset.GenConfig(**TINY), out, n_workers=2, progress=False)
    assert _checksums(out) == _checksums(reference)


def test_sample_i_does_not_depend_on_set_size(reference, tmp_path):
    out = tmp_path / "grasps"
    dataset.generate(dataset.GenConfig(**(TINY | {"n_objects": 3})), out, n_workers=0, progress=False)
    a = dataset.load(out).drop(columns=["depth"])
    b = dataset.load(reference).drop(columns=["depth"]).head(len(a))
    assert a.drop(columns=["push_forces"]).equals(b.drop(columns=["push_forces"]))


_SCRIPT = """
import signal
import sys
# a background shell starts its jobs with SIGINT ignored; restore Python's Ctrl-C handling
signal.signal(signal.SIGINT, signal.default_int_handler)
from dyngrasp.datasets import dataset
cfg = dataset.GenConfig(**{cfg})
dataset.generate(cfg, sys.argv[1], n_workers=0, progress=False)
"""


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGINT])
def test_resume_after_kill_gives_identical_dataset(reference, tmp_path, sig):
    out = tmp_path / "grasps"
    script = tmp_path / "gen.py"
    script.write_text(_SCRIPT.format(cfg=repr(TINY)))
    env = dict(os.environ, MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"))
    proc = subprocess.Popen([sys.executable, str(script), str(out)], env=env)
    deadline = time.time() + 120
    while time.time() < deadline and not (out / "shard-00000.parquet").exists():
        time.sleep(0.02)
    assert (out / "shard-00000.parquet").exists(), "the first shard never appeared"
    proc.send_signal(sig)
    proc.wait(timeout=60)
    assert not (out / "manifest.json").exists(), "killed too late to test resuming"
    done_before = sorted(p.name for p in out.glob("shard-*.parquet"))
    man = dataset.generate(dataset.GenConfig(**TINY), out, n_workers=0, progress=False)
    assert man["n_rows"] == 10
    assert _checksums(out) == _checksums(reference)
    assert not list(out.glob(".*tmp"))
    assert len(done_before) >= 1


def test_other_params_start_over(reference, tmp_path):
    out = tmp_path / "grasps"
    dataset.generate(dataset.GenConfig(**(TINY | {"seed": 99})), out, n_workers=0, progress=False)
    dataset.generate(dataset.GenConfig(**TINY), out, n_workers=0, progress=False)
    assert _checksums(out) == _checksums(reference)


def test_other_code_starts_over(reference, tmp_path, monkeypatch):
    """Shards left by other code (the episode, the hand model) are never resumed: a changed code
    key throws away a finished dataset's shards and every half-done one's."""
    import shutil

    out = tmp_path / "grasps"
    shutil.copytree(reference, out)
    stale = out / "shard-00000.parquet"
    stale.write_bytes(b"rows made by other code")
    (out / "manifest.json").unlink()  # a half-done run: its shards would be resumed under the same key
    monkeypatch.setattr(dataset, "code_key", lambda modules=(): "other-code")
    dataset.generate(dataset.GenConfig(**TINY), out, n_workers=0, progress=False)
    assert _checksums(out) == _checksums(reference)
    assert json.loads((out / "manifest.json").read_text())["code_key"] == "other-code"


def test_code_key_covers_the_hand_model(tmp_path, monkeypatch):
    import shutil

    from dyngrasp.infra.paths import HAND_DIR

    k0 = dataset.code_key()
    hand_copy = tmp_path / "hand"
    shutil.copytree(HAND_DIR, hand_copy)
    monkeypatch.setattr(dataset, "HAND_DIR", hand_copy)
    assert dataset.code_key() == k0
    (hand_copy / "README.md").write_text("notes only")  # documentation is not an input
    assert dataset.code_key() == k0
    xml = hand_copy / "hand.xml"
    xml.write_text(xml.read_text().replace('friction="1.2 0.01 0.0001"', 'friction="1.1 0.01 0.0001"'))
    assert dataset.code_key() != k0
    assert dataset.code_key(("dyngrasp.datasets.onpolicy",)) != dataset.code_key()


def test_finished_dataset_is_not_regenerated(reference):
    before = (reference / "manifest.json").stat().st_mtime_ns
    dataset.generate(dataset.GenConfig(**TINY), reference, n_workers=0, progress=False)
    assert (reference / "manifest.json").stat().st_mtime_ns == before


def test_gesture_dataset(tmp_path):
    out = tmp_path / "gestures"
    cfg = dataset.GenConfig(kind="gesture", n_objects=8, objects_per_shard=4, seed=1, settle_s=0.2)
    man = dataset.generate(cfg, out, n_workers=0, progress=False)
    df = dataset.load(out)
    assert man["n_rows"] == 8 and set(df["gesture"]) <= {"medium_wrap", "power", "precision"}
    for _, r in df.iterrows():
        assert r["gesture"] == gestures.gesture_label([r.extent_x, r.extent_y, r.extent_z])


@pytest.mark.parametrize("extents, label", [
    ((0.12, 0.03, 0.03), "medium_wrap"),  # a rod
    ((0.03, 0.12, 0.025), "medium_wrap"),
    ((0.08, 0.05, 0.002), "power"),  # a card is long but not a rod
    ((0.06, 0.05, 0.04), "power"),
    ((0.035, 0.03, 0.03), "precision"),
    ((0.04, 0.04, 0.04), "precision"),  # not more than 4 cm
])
def test_gesture_label_rule(extents, label):
    assert gestures.gesture_label(extents) == label


@pytest.mark.parametrize("kw, message", [
    ({"n_objects": -3}, "n_objects must be a positive integer"),
    ({"grasps_per_object": 0}, "grasps_per_object"),
    ({"density": (900.0, 300.0)}, "inverted"),
    ({"object_types": ("box", "torus")}, "unknown object type 'torus'"),
    ({"kind": "images"}, "dataset kind"),
    ({"seed": -1}, "seed"),
    ({"depth_noise": (0.0, 0.5)}, "depth_noise"),
    ({"randomization": {"friction_scale": (1.2, 0.8), "mass_scale": (1, 1), "actuator_scale": (1, 1)}}, "inverted"),
])
def test_bad_config(kw, message):
    with pytest.raises(ValueError, match=message):
        dataset.GenConfig(**(TINY | kw))


def test_bad_action_space():
    with pytest.raises(ValueError, match="action space q"):
        actions.ActionSpace(q=(0.5, 1.5))
    with pytest.raises(ValueError, match="inverted"):
        actions.ActionSpace(x=(0.03, -0.03))


def test_bad_workers(tmp_path):
    with pytest.raises(ValueError, match="n_workers"):
        dataset.generate(dataset.GenConfig(**TINY), tmp_path / "x", n_workers=-1)


def test_load_missing(tmp_path):
    with pytest.raises(FileNotFoundError, match="manifest"):
        dataset.load(tmp_path)


def test_action_sampling_in_space():
    sp = actions.ActionSpace()
    a = sp.sample(np.random.default_rng(0), phi0=0.4, n=2000)
    assert a.shape == (2000, 7)
    assert a[:, :3].min() >= -0.03 and a[:, :3].max() <= 0.03
    assert a[:, 5].min() >= 0.4 - 1.57 and a[:, 5].max() <= 0.4 + 1.57
    assert a[:, 6].min() >= 0.2 and a[:, 6].max() <= 1.0


def test_balanced_gesture_draw_gives_each_class_in_turn():
    cfg = dataset.GenConfig(kind="gesture", n_objects=9, settle_s=0.1, balance_gestures=True)
    for i in range(9):
        obj = dataset.draw_object(cfg, i, np.random.default_rng([cfg.seed, i]))
        assert gestures.gesture_label(obj.extents) == gestures.GESTURES[i % 3]
    # the draw depends on the seed and the index only
    a = dataset.draw_object(cfg, 4, np.random.default_rng([cfg.seed, 4]))
    b = dataset.draw_object(cfg, 4, np.random.default_rng([cfg.seed, 4]))
    assert a.params == b.params


def test_balanced_draw_fails_clearly_when_a_class_is_impossible():
    ranges = {k: dict(v) for k, v in dataset.objects.DEFAULT_SIZE_RANGES.items()}
    cfg = dataset.GenConfig(kind="gesture", n_objects=3, balance_gestures=True, object_types=("card",),
                            size_ranges=ranges)
    with pytest.raises(ValueError, match="no medium_wrap object"):
        dataset.draw_object(cfg, 0, np.random.default_rng(0))


@pytest.mark.parametrize("kind", dataset.objects.TRAINING_TYPES)
def test_shape_extents_match_the_mesh(kind):
    rng = np.random.default_rng(3)
    for _ in range(3):
        params = dataset.objects.sample_params(kind, rng)
        obj = dataset.objects.make_shape(kind, params, rng)
        np.testing.assert_allclose(dataset.objects.shape_extents(kind, params), sorted(obj.extents, reverse=True),
                                   atol=1.5e-3)


def test_network_images_views(reference):
    df = dataset.load(reference)
    assert inputs.network_images(df, 0.0).shape == (len(df), 24, 32)
    v = inputs.network_images(df, 0.006)
    assert v.shape == (len(df), 24, 32) and v.min() >= 0.0
    np.testing.assert_array_equal(v[0], dataset.perception.canonical_view(inputs.canonical_maps(df.head(1))[0], 0.006))
