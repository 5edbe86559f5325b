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


def test_min_pool_is_the_block_minimum(rng):
    a = rng.random((240, 320)).astype(np.float32)
    for kr, kc in ((1, 1), (2, 2), (10, 10), (3, 4)):
        h, w = 240 // kr, 320 // kc
        ref = a[:h * kr, :w * kc].reshape(h, kr, w, kc).min(axis=(1, 3))
        assert np.array_equal(perception.min_pool(a[:h * kr, :w * kc], kr, kc), ref)
    with pytest.raises(ValueError, match="multiple"):
        perception.min_pool(a, 7, 7)


def test_object_pixels_are_the_backprojected_mask(rng):
    obj = objects.make_shape("box", {"x": 0.05, "y": 0.03, "z": 0.02}, rng)
    sc = scene.build_scene(obj, pos_xy=(0.02, -0.01), yaw=0.4)
    d = sc.new_data()
    cam = sc.config.camera
    with perception.DepthCamera(sc) as dc:
        depth = dc.render(d)
    pts = perception.backproject(depth, cam)
    mask = pts[..., 2] > perception.SEGMENT_THRESHOLD_M
    px = perception.object_pixels(depth, cam)
    assert np.array_equal(px.points, pts[mask]) and np.array_equal(px.depth, depth[mask])
    a = perception.estimate_pose(depth, cam)
    b = perception.estimate_pose(depth, cam, pixels=px)
    assert np.array_equal(a.centroid, b.centroid) and (a.phi0, a.length, a.width, a.n_pixels) == (
        b.phi0, b.length, b.width, b.n_pixels)


def _scenes_for_window(rng):
    """Scenes where the window must hold: shapes of every type anywhere in view, a card, a YCB object,
    an object half out of the image, and the hand lowered into the view over the object."""
    out = []
    for i, kind in enumerate(objects.TRAINING_TYPES):
        obj = objects.random_training_object(rng, kind=kind)
        out.append(scene.build_scene(obj, pos_xy=tuple(rng.uniform(-0.06, 0.06, 2)), yaw=float(rng.uniform(-3, 3))))
    out.append(scene.build_scene(objects.make_shape("card", {"length": 0.08, "width": 0.05, "thickness": 0.001}, rng),
                                 pos_xy=(0.01, 0.02), yaw=0.3))
    out.append(scene.build_scene(objects.load_ycb("a_cups"), pos_xy=(-0.02, 0.01), yaw=1.0))
    out.append(scene.build_scene(objects.make_shape("box", {"x": 0.05, "y": 0.05, "z": 0.03}, rng),
                                 pos_xy=(0.155, 0.0), yaw=0.0))  # across the image edge
    return out


def test_windowed_ray_cast_equals_a_cast_of_every_pixel(rng):
    """The background cache and the object's window give the full cast's image bit for bit."""
    for k, sc in enumerate(_scenes_for_window(rng)):
        d = sc.new_data()
        scene.settle(sc, d, 0.05)
        if k == 0:  # the hand in view, just above the object: it is in the background and the window
            scene.set_wrist_pose(sc.model, d, [0.0, 0.0, 0.12], teleport=True)
            import mujoco

            mujoco.mj_forward(sc.model, d)
        with perception.DepthCamera(sc) as fast, perception.DepthCamera(sc, window=False) as full:
            a, b = fast.render(d), full.render(d)
        assert np.array_equal(a, b), k
    # an empty table: no object body, the whole image is cast
    sc = scene.build_scene(None)
    with perception.DepthCamera(sc) as fast, perception.DepthCamera(sc, window=False) as full:
        assert np.array_equal(fast.render(sc.new_data()), full.render(sc.new_data()))


def test_object_window_bounds_the_object(rng):
    import mujoco

    obj = objects.make_shape("box", {"x": 0.04, "y": 0.04, "z": 0.02}, rng)
    sc = scene.build_scene(obj, pos_xy=(0.0, 0.0), yaw=0.0)
    d = sc.new_data()
    mujoco.mj_forward(sc.model, d)
    cam = sc.config.camera
    win = perception.object_window(sc.model, d, sc.model.body("object").id, d.cam("overhead").xpos,
                                   d.cam("overhead").xmat.reshape(3, 3), cam, np.array([1, 0, 1, 0, 0, 0], np.uint8))
    r0, r1, c0, c1 = win
    with perception.DepthCamera(sc, window=False) as full:
        depth = full.render(d)
    rows, cols = np.nonzero(depth < cam.height - perception.SEGMENT_THRESHOLD_M)
    assert r0 <= rows.min() and rows.max() < r1 and c0 <= cols.min() and cols.max() < c1
    assert (r1 - r0) * (c1 - c0) < 0.2 * cam.width * cam.height_px  # a small part of the image
