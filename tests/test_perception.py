import numpy as np
import pytest

from dyngrasp import config
from dyngrasp.sim import objects, perception, scene
from dyngrasp.studies import world
from dyngrasp.sim.scene import CameraConfig
from dyngrasp.sim.scene import SceneConfig


def test_pool_keeps_nearest_surface():
    depth = np.full((240, 320), 0.5, np.float32)
    depth[13, 27] = 0.499  # one native pixel of a thin object
    pooled = perception.pool_depth(depth)
    assert pooled.shape == (24, 32)
    assert pooled[1, 2] == pytest.approx(0.499)
    assert (pooled == 0.5).sum() == 24 * 32 - 1
    with pytest.raises(ValueError, match="multiple"):
        perception.pool_depth(np.zeros((100, 100)))


def test_empty_table_has_no_object():
    sc = scene.build_scene(None)
    d = sc.new_data()
    with perception.DepthCamera(sc) as cam:
        depth = cam.render(d)
    # the table plane back-projects to z = 0
    pts = perception.backproject(depth, sc.config.camera)
    assert np.abs(pts[..., 2]).max() < 5e-4
    with pytest.raises(perception.PerceptionError, match="object pixels"):
        perception.estimate_pose(depth, sc.config.camera)


def test_image_axes_match_world(rng):
    """An object at +x, +y appears at the right, top of the image and is located there."""
    from dyngrasp.sim import objects

    obj = objects.make_shape("box", {"x": 0.04, "y": 0.02, "z": 0.02}, rng)
    sc = scene.build_scene(obj, pos_xy=(0.06, 0.04), yaw=0.0)
    d = sc.new_data()
    with perception.DepthCamera(sc) as cam:
        depth = cam.render(d)
    rows, cols = np.nonzero(depth < sc.config.camera.height - 0.001)
    assert cols.mean() > 160 and rows.mean() < 120
    est = perception.estimate_pose(depth, sc.config.camera)
    np.testing.assert_allclose(est.centroid[:2], d.body("object").xipos[:2], atol=1.5e-3)


def test_angle_error_modulo_symmetry():
    assert perception.angle_error(0.1, np.pi + 0.1, np.pi) == pytest.approx(0.0, abs=1e-12)
    assert perception.angle_error(0.05, -0.05, np.pi) == pytest.approx(0.1)
    assert perception.angle_error(0.0, np.pi / 2 - 0.01, np.pi / 2) == pytest.approx(0.01)


def test_perception_accuracy_random_objects():
    """The issue's targets (3 mm, 3 degrees) on random objects of every type."""
    p = config.load_params()
    df = world.perception_accuracy(42, seed=99, config=SceneConfig.from_params(p),
                                   size_ranges=objects.size_ranges_from_params(p),
                                   density=p["objects"]["density_kg_m3"], workspace_half=0.05,
                                   settle_s=0.3, progress=False)
    s = world.summarize_perception(df)
    assert set(df["kind"]) == set(p["objects"]["sizes"])
    assert s["centroid_xy_err_mm_mean"] < 3.0
    assert s["centroid_xy_err_mm_p95"] < 5.0
    assert s["phi0_err_deg_mean"] < 3.0
    assert s["phi0_n_defined"] >= 25


def test_camera_config_errors():
    with pytest.raises(ValueError, match="camera height"):
        CameraConfig(height=-1)
    with pytest.raises(ValueError, match="fovy"):
        CameraConfig(fovy_deg=200)


@pytest.mark.parametrize("kind", ["box", "sphere", "prism", "card"])
def test_raycast_and_gl_depth_agree(kind, rng):
    """The ray-cast depth camera (used for data) and the GL renderer give the same image."""
    from dyngrasp.sim import objects

    obj = objects.random_training_object(rng, kind=kind)
    sc = scene.build_scene(obj, pos_xy=(0.03, -0.02), yaw=0.4)
    d = sc.new_data()
    with perception.DepthCamera(sc, "raycast") as a, perception.DepthCamera(sc, "gl") as b:
        ra, gl = a.render(d), b.render(d)
    assert ra.shape == gl.shape == (240, 320)
    assert np.abs(ra - gl).max() < 5e-4  # well under a millimetre everywhere
    with pytest.raises(ValueError, match="backend"):
        perception.DepthCamera(sc, "lidar")
