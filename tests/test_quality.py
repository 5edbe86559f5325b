import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from dyngrasp.sim.quality import contact_wrenches, q1
from dyngrasp.datasets.dataset import GenConfig
from dyngrasp.datasets import dataset

# six contacts at the face centres of a cube of half-size 1, normals pointing inward
CUBE_P = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)
CUBE_N = -CUBE_P


def test_frictionless_contacts_on_a_sphere_are_never_force_closure():
    rng = np.random.default_rng(0)
    d = rng.normal(size=(12, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    # all normals pass through the centre: no torque can be resisted
    assert q1(0.05 * d, -d, 0.0, np.zeros(3)) == 0.0
    assert q1(CUBE_P, CUBE_N, 0.0, np.zeros(3)) == 0.0


def test_q1_grows_with_friction():
    vals = [q1(CUBE_P, CUBE_N, mu, np.zeros(3)) for mu in (0.1, 0.3, 0.6, 1.0)]
    assert vals[0] > 0 and np.all(np.diff(vals) > 0)


def test_two_antipodal_hard_contacts_cannot_resist_torque_about_their_axis():
    p = np.array([[1, 0, 0], [-1, 0, 0]], float)
    assert q1(p, -p, 1.0, np.zeros(3)) == 0.0


def test_invariance_to_rigid_motion_and_order():
    rng = np.random.default_rng(1)
    p = CUBE_P + rng.normal(0, 0.05, CUBE_P.shape)
    base = q1(p, CUBE_N, 0.5, np.zeros(3), torque_scale=1.0)
    t = np.array([0.4, -2.0, 3.0])
    assert q1(p + t, CUBE_N, 0.5, t, torque_scale=1.0) == pytest.approx(base, rel=1e-9)
    # under rotation the linearised cones turn about their normals differently (the tangent
    # basis follows the world axes), so Q1 agrees up to the linearisation error
    R = Rotation.from_rotvec([0.3, -0.7, 1.1]).as_matrix()
    fine = q1(p, CUBE_N, 0.5, np.zeros(3), torque_scale=1.0, n_edges=24)
    moved = q1(p @ R.T + t, CUBE_N @ R.T, 0.5, t, torque_scale=1.0, n_edges=24)
    assert moved == pytest.approx(fine, rel=0.01)
    perm = rng.permutation(len(p))
    assert q1(p[perm], CUBE_N[perm], 0.5, np.zeros(3), torque_scale=1.0) == pytest.approx(base, rel=1e-9)


def test_symmetric_contact_sets_are_symmetric():
    # rotating the symmetric cube grasp by 90 degrees about z maps it onto itself
    R = Rotation.from_rotvec([0, 0, np.pi / 2]).as_matrix()
    a = q1(CUBE_P, CUBE_N, 0.4, np.zeros(3))
    b = q1(CUBE_P @ R.T, CUBE_N @ R.T, 0.4, np.zeros(3))
    assert a == pytest.approx(b, rel=1e-6)


def test_known_upper_bound():
    # wrenches have force part of norm sqrt(1 + mu^2) at most; Q1 cannot exceed that
    mu = 0.5
    assert 0 < q1(CUBE_P, CUBE_N, mu, np.zeros(3)) <= np.sqrt(1 + mu**2)


def test_degenerate_inputs_give_zero():
    assert q1(np.zeros((0, 3)), np.zeros((0, 3)), 0.5, np.zeros(3)) == 0.0
    assert q1(CUBE_P[:1], CUBE_N[:1], 0.5, np.zeros(3)) == 0.0
    coplanar = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0]], float)
    assert q1(coplanar, -coplanar, 0.0, np.zeros(3)) == 0.0


def test_bad_inputs_raise():
    with pytest.raises(ValueError, match="same shape"):
        q1(CUBE_P, CUBE_N[:3], 0.5, np.zeros(3))
    with pytest.raises(ValueError, match="mu"):
        q1(CUBE_P, CUBE_N, -0.1, np.zeros(3))
    with pytest.raises(ValueError, match="non-zero"):
        q1(CUBE_P, np.zeros_like(CUBE_N), 0.5, np.zeros(3))


def test_edges_have_unit_normal_force():
    w = contact_wrenches(CUBE_P, CUBE_N, 0.7, np.zeros(3), n_edges=8)
    assert w.shape == (48, 6)
    f = w[:, :3].reshape(6, 8, 3)
    np.testing.assert_allclose(np.einsum("cek,ck->ce", f, CUBE_N), 1.0)


def test_per_contact_friction():
    a = q1(CUBE_P, CUBE_N, np.full(6, 0.5), np.zeros(3))
    assert a == pytest.approx(q1(CUBE_P, CUBE_N, 0.5, np.zeros(3)))
    assert q1(CUBE_P, CUBE_N, [0.5, 0.5, 0.5, 0.5, 0.5, 1.0], np.zeros(3)) >= a
    with pytest.raises(ValueError, match="one per contact"):
        q1(CUBE_P, CUBE_N, [0.5, 0.5], np.zeros(3))


def test_q1_of_a_simulated_held_grasp():
    """Contacts read from MuJoCo after the lift: normals point into the object, Q1 > 0."""
    from dyngrasp import config
    from dyngrasp.sim import episode, objects, quality
    from dyngrasp.studies import probes

    cfg = GenConfig.from_params(config.load_params(), "grasp")
    obj = objects.make_shape("sphere", {"radius": 0.03}, np.random.default_rng(0), density=300)
    pl = dataset.place(obj, (0.0, 0.0), 0.0, cfg)
    cap = {}

    def rec(phase, m, d):
        if phase == "hold_lifted":
            cap["contacts"] = quality.mujoco_contacts(m, d)
            cap["com"] = d.body("object").xipos.copy()

    r = episode.run_episode(pl.scene, pl.state, pl.centroid, pl.gesture, [0.0, -0.01, 0.0, 0.0, 0.2, 0.0, 0.8],
                            np.random.default_rng(0), cfg.episode, recorder=rec)
    assert r.success
    p, n, mu = cap["contacts"]
    assert len(p) >= 3 and np.all(mu > 0)
    to_com = cap["com"] - p
    to_com /= np.linalg.norm(to_com, axis=1, keepdims=True)
    assert np.all(np.einsum("ij,ij->i", to_com, n) > 0.95)  # a sphere: normals through its centre
    assert q1(p, n, mu, cap["com"], torque_scale=0.03) > 0.05


def test_heatmap_near_far_pools_the_cells_around_the_centroid():
    """The heat map's trials pooled within 1 cm of the perceived centroid and beyond, each with its
    Wilson interval; a cell on the 1 cm circle counts as near; a bad radius is refused."""
    import pandas as pd

    from dyngrasp.infra.metrics import wilson_interval
    from dyngrasp.studies import probes

    cells = pd.DataFrame({"x_m": [0.0, 0.01, 0.02, -0.02], "y_m": [0.0, 0.0, 0.0, 0.02],
                          "successes": [2, 4, 9, 7], "trials": [10, 10, 10, 10]})
    s = probes.heatmap_near_far(cells)
    assert s["near"] == {"cells": 2, "successes": 6, "trials": 20, "rate": 0.3, "ci95": list(wilson_interval(6, 20))}
    assert s["far"]["cells"] == 2 and s["far"]["rate"] == 0.8 and s["radius_m"] == 0.01
    empty = probes.heatmap_near_far(cells, radius_m=0.05)["far"]  # every cell near: nothing beyond
    assert empty["trials"] == 0 and empty["ci95"] is None and np.isnan(empty["rate"])
    with pytest.raises(ValueError, match="radius"):
        probes.heatmap_near_far(cells, radius_m=0.0)
    assert probes.near_far_sentence(s).startswith("grasps more than 1 cm from the centroid")  # 6/20 vs 16/20
    even = cells.assign(successes=[4, 5, 6, 5])
    assert probes.near_far_sentence(probes.heatmap_near_far(even)) == "the two intervals overlap: the grid does not separate them"
    low = cells.assign(successes=[190, 190, 20, 40], trials=[200, 200, 200, 200])
    assert probes.near_far_sentence(probes.heatmap_near_far(low)).startswith("grasps within 1 cm of the centroid")
    assert probes.near_far_sentence(probes.heatmap_near_far(cells, 0.05)) == "one of the two pools has no trials"
