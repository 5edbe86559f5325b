"""The canonical input: height maps in the frame of the perceived centroid and phi0."""
import numpy as np
import pytest

from dyngrasp.learn import nets
from dyngrasp.sim import perception, scene, testsets
from dyngrasp.studies import world


def _view(obj, xy, yaw, cell=0.004):
    sc = scene.build_scene(obj, pos_xy=xy, yaw=yaw)
    d = sc.new_data()
    scene.settle(sc, d, 0.3)
    with perception.DepthCamera(sc) as cam:
        depth = cam.render(d)
    est = perception.estimate_pose(depth, sc.config.camera)
    hmap = perception.canonical_heightmap(depth, sc.config.camera, est.centroid, est.phi0)
    return perception.canonical_view(hmap, cell), est, d


@pytest.mark.parametrize("cell", perception.VIEW_CELLS_M)
def test_shifted_and_rotated_scene_gives_the_same_canonical_image(cell):
    """An L-block (no symmetry of its footprint) placed at two positions and yaws."""
    obj = testsets.unseen_shape("l_block", {"long": 0.080, "short": 0.050, "width": 0.020, "thickness": 0.020},
                                np.random.default_rng(0))
    a, ea, _ = _view(obj, (0.0, 0.0), 0.3, cell)
    b, eb, _ = _view(obj, (0.035, -0.025), 0.3 + 1.1, cell)
    assert abs(((eb.phi0 - ea.phi0) - 1.1 + np.pi / 2) % np.pi - np.pi / 2) < 0.05  # phi0 turned with it
    if abs((eb.phi0 - ea.phi0) - 1.1) > 1.0:  # phi0 is defined modulo pi: the same frame turned by pi
        b = np.rot90(b, 2)
    on = (a > 0.005) | (b > 0.005)
    assert on.sum() > 20
    # the same cells are covered and their heights agree to pixel sampling
    assert np.mean((a > 0.005) == (b > 0.005)) > 0.97
    assert np.abs(a - b).mean() < 0.001
    # and the image is not what the pooled world-frame input sees (that one moves with the object)
    assert a.shape == b.shape == perception.POOLED_SHAPE


def test_canonical_map_axes_and_heights(rng):
    """A box elongated along world y: phi0 = +-pi/2, its long side along the image columns,
    its top at its height above the table, the table at 0."""
    from dyngrasp.sim import objects

    obj = objects.make_shape("box", {"x": 0.03, "y": 0.09, "z": 0.025}, rng)
    v, est, _ = _view(obj, (0.02, 0.01), 0.0, 0.006)
    assert abs(abs(est.phi0) - np.pi / 2) < 0.03
    rows, cols = np.nonzero(v > 0.01)
    assert np.ptp(cols) * 0.006 == pytest.approx(0.09, abs=0.013)
    assert np.ptp(rows) * 0.006 == pytest.approx(0.03, abs=0.013)
    assert v.max() == pytest.approx(0.025, abs=0.002) and v.min() == 0.0
    assert abs(cols.mean() + 0.5 - 16) < 1.5 and abs(rows.mean() + 0.5 - 12) < 1.5  # centred


def test_canonical_view_pooling_and_errors():
    h = np.zeros(perception.CANONICAL_SHAPE, np.float32)
    h[36, 48] = 0.01  # just right and below the centre
    for cell in perception.VIEW_CELLS_M:
        v = perception.canonical_view(h, cell)
        assert v.shape == (24, 32) and v.max() == pytest.approx(0.01) and v[12, 16] == pytest.approx(0.01)
    assert perception.canonical_view(np.stack([h, h]), 0.004).shape == (2, 24, 32)
    with pytest.raises(ValueError, match="view cell"):
        perception.canonical_view(h, 0.005)
    with pytest.raises(ValueError, match="shape"):
        perception.canonical_view(np.zeros((24, 32)), 0.004)


def test_action_input_turns_offsets_into_the_canonical_frame():
    """The same physical grasp relative to the object gives the same network action whatever
    the object's yaw: offsets along the long axis become +x."""
    u_world = np.array([[0.02 * np.cos(0.7), 0.02 * np.sin(0.7), 0.01, 0.1, 0.2, 0.7 + 0.3, 0.5]])
    a = nets.action_input(u_world, 0.7, canonical=True)
    np.testing.assert_allclose(a[0], [0.02, 0.0, 0.01, 0.1, 0.2, 0.3, 0.5], atol=1e-7)
    b = nets.action_input(u_world, 0.7, canonical=False)  # the paper's input: world offsets
    np.testing.assert_allclose(b[0, :2], u_world[0, :2], atol=1e-7)
    assert b[0, 5] == pytest.approx(0.3)
    per_row = nets.action_input(np.repeat(u_world, 2, 0), np.array([0.7, 0.7]), canonical=True)
    np.testing.assert_allclose(per_row, np.repeat(a, 2, 0), atol=1e-7)


def test_planner_scores_a_turned_scene_alike():
    """The planner's canonical DGQNN gives (nearly) the same score to the same relative grasp
    of the same object at another position and yaw (untrained weights: the input decides)."""
    import torch

    from dyngrasp.plan.planner import Planner

    torch.manual_seed(0)
    pl = Planner(nets.GSNN(view_cell_m=0.006), nets.DGQNN(view_cell_m=0.004))
    obj = testsets.unseen_shape("l_block", {"long": 0.080, "short": 0.050, "width": 0.020, "thickness": 0.020},
                                np.random.default_rng(0))
    out = []
    for xy, yaw in (((0.0, 0.0), 0.3), ((0.03, 0.02), 0.3 + 0.8)):
        sc = scene.build_scene(obj, pos_xy=xy, yaw=yaw)
        d = sc.new_data()
        scene.settle(sc, d, 0.3)
        with perception.DepthCamera(sc) as cam:
            depth = cam.render(d)
        images, est = pl.perceive(depth)
        rel = np.array([0.01, -0.005])  # in the object frame
        c, s = np.cos(est.phi0), np.sin(est.phi0)
        u = np.array([[c * rel[0] - s * rel[1], s * rel[0] + c * rel[1], 0.0, 0.0, 0.3, est.phi0 + 0.2, 0.6]])
        out.append(pl.score(images, u, est.phi0, "power")[0])
    assert out[0] == pytest.approx(out[1], abs=0.02)
