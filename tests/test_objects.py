import mujoco
import numpy as np
import pytest
import trimesh

from dyngrasp.sim import objects, perception, scene
from dyngrasp.studies import world


def _rests_and_renders(obj, xy=(0.01, -0.01), yaw=0.4):
    sc = scene.build_scene(obj, pos_xy=xy, yaw=yaw)
    d = sc.new_data()
    scene.settle(sc, d, 0.5)
    p1, q1 = d.body("object").xipos.copy(), d.body("object").xquat.copy()
    scene.settle(sc, d, 0.5)
    p2, q2 = d.body("object").xipos.copy(), d.body("object").xquat.copy()
    assert np.all(np.isfinite(d.qpos))
    assert [w.number for w in d.warning] == [0] * len(d.warning)
    moved = np.linalg.norm(p2 - p1)
    assert moved < 5e-4, f"{obj.name} still moving after settling ({1000 * moved:.2f} mm in 0.5 s)"
    turned = 2 * np.arccos(min(1.0, abs(float(q1 @ q2))))
    # a thin object on two hull contacts (the YCB spatula) may rock by a degree or so
    assert turned < 0.05, f"{obj.name} still turning after settling ({turned:.3f} rad in 0.5 s)"
    assert d.body("object").xipos[2] > 0  # above the table
    with perception.DepthCamera(sc) as cam:
        depth = cam.render(d)
    n = int((depth < sc.config.camera.height - perception.SEGMENT_THRESHOLD_M).sum())
    assert n > 20, f"{obj.name} not visible in the depth image ({n} pixels)"
    return sc, d


@pytest.mark.parametrize("kind", objects.TRAINING_TYPES)
def test_training_type_loads_rests_renders(kind, rng):
    for i in range(3):
        obj = objects.random_training_object(rng, kind=kind)
        assert obj.mass > 0 and np.all(np.linalg.eigvalsh(obj.inertia) > 0)
        assert obj.mesh.bounds[0, 2] == pytest.approx(0.0, abs=1e-9)
        _rests_and_renders(obj)


def test_thin_card_one_millimetre(rng):
    obj = objects.make_shape("card", {"length": 0.08, "width": 0.05, "thickness": 0.001}, rng)
    assert obj.extents[2] == pytest.approx(0.001)
    _rests_and_renders(obj)


def test_mass_from_density(rng):
    obj = objects.make_shape("box", {"x": 0.1, "y": 0.05, "z": 0.02}, rng, density=800)
    assert obj.mass == pytest.approx(800 * 0.1 * 0.05 * 0.02)
    # inertia of a box about its centre, in its resting axes: same eigenvalues
    m = obj.mass
    expected = sorted(m / 12 * np.array([0.05**2 + 0.02**2, 0.1**2 + 0.02**2, 0.1**2 + 0.05**2]))
    np.testing.assert_allclose(sorted(np.linalg.eigvalsh(obj.inertia)), expected, rtol=1e-6)


def test_same_seed_same_object():
    a = objects.random_training_object(np.random.default_rng(5))
    b = objects.random_training_object(np.random.default_rng(5))
    assert a.kind == b.kind and a.params == b.params
    np.testing.assert_array_equal(a.mesh.vertices, b.mesh.vertices)


YCB_NAMES = sorted(objects.ycb_index())


def test_ycb_copy_is_complete():
    assert len(YCB_NAMES) == 78
    assert len(objects.ycb_test50()) == 50
    assert "chain" not in objects.ycb_test50()


@pytest.mark.parametrize("name", YCB_NAMES)
def test_ycb_loads_rests_renders(name):
    obj = objects.load_ycb(name)
    assert obj.mass == pytest.approx(objects.ycb_index()[name]["mass_kg"])
    assert 1 <= len(obj.geoms) <= 4
    _rests_and_renders(obj, xy=(0.0, 0.0), yaw=0.0)


def test_nonconvex_mesh_gets_cached_decomposition(tmp_path):
    torus = trimesh.creation.torus(0.03, 0.01, major_sections=20, minor_sections=10)
    path = tmp_path / "torus.obj"
    torus.export(path)
    hulls = objects.convex_decomposition(objects._load_trimesh(path, 1.0), cache_dir=tmp_path / "c")
    assert len(hulls) > 1 and all(h.is_convex for h in hulls)
    assert len(list((tmp_path / "c").glob("*.npz"))) == 1
    again = objects.convex_decomposition(objects._load_trimesh(path, 1.0), cache_dir=tmp_path / "c")
    assert len(again) == len(hulls)
    obj = objects.load_mesh_object(path, density=1000)
    assert obj.mass == pytest.approx(1000 * torus.volume, rel=1e-6)
    _rests_and_renders(obj)


def test_convex_mesh_is_its_own_hull(tmp_path):
    path = tmp_path / "b.stl"
    trimesh.creation.box((0.04, 0.03, 0.02)).export(path)
    obj = objects.load_mesh_object(path, mass=0.1)
    assert len(obj.geoms) == 1 and obj.mass == 0.1


def test_scale_factor(tmp_path):
    path = tmp_path / "mm.stl"
    trimesh.creation.box((40, 30, 20)).export(path)  # millimetres
    with pytest.raises(objects.MeshError, match="absurd size.*millimetres"):
        objects.load_mesh_object(path)
    obj = objects.load_mesh_object(path, scale=0.001)
    np.testing.assert_allclose(sorted(obj.extents), [0.02, 0.03, 0.04], atol=1e-9)


def test_missing_file():
    with pytest.raises(FileNotFoundError, match="nope.stl"):
        objects.load_mesh_object("/nonexistent/nope.stl")


def test_empty_file(tmp_path):
    path = tmp_path / "empty.stl"
    path.write_bytes(b"")
    with pytest.raises(objects.MeshError, match="empty.stl"):
        objects.load_mesh_object(path)


def test_garbage_file(tmp_path):
    path = tmp_path / "garbage.obj"
    path.write_text("this is not a mesh\n")
    with pytest.raises(objects.MeshError, match="garbage.obj"):
        objects.load_mesh_object(path)


def test_zero_volume_mesh(tmp_path):
    path = tmp_path / "flat.stl"
    flat = trimesh.Trimesh(vertices=[[0, 0, 0], [0.05, 0, 0], [0, 0.05, 0], [0.05, 0.05, 0]],
                           faces=[[0, 1, 2], [1, 3, 2]])
    flat.export(path)
    with pytest.raises(objects.MeshError, match="flat.stl.*zero volume"):
        objects.load_mesh_object(path)


def test_huge_mesh(tmp_path):
    path = tmp_path / "huge.stl"
    trimesh.creation.box((2.0, 1.0, 1.0)).export(path)
    with pytest.raises(objects.MeshError, match="huge.stl.*absurd size"):
        objects.load_mesh_object(path)


def test_bad_shape_params(rng):
    with pytest.raises(ValueError, match="unknown object type 'torus'"):
        objects.make_shape("torus", {}, rng)
    with pytest.raises(ValueError, match="positive"):
        objects.make_shape("box", {"x": -0.01, "y": 0.02, "z": 0.02}, rng)
    with pytest.raises(ValueError, match="inverted|lo <= hi"):
        objects.sample_params("sphere", rng, {"sphere": {"radius": (0.05, 0.01)}})
    with pytest.raises(ValueError, match="density"):
        objects.make_shape("sphere", {"radius": 0.02}, rng, density=0)


def test_min_area_rectangle():
    pts = np.array([[0, 0], [4, 0], [4, 1], [0, 1]], float)
    c, s = np.cos(0.3), np.sin(0.3)
    rot = pts @ np.array([[c, s], [-s, c]])
    angle, length, width = objects.min_area_rectangle(rot)
    assert angle == pytest.approx(0.3, abs=1e-9)
    assert (length, width) == pytest.approx((4, 1))


def test_mujoco_mass_matches(rng):
    obj = objects.make_shape("cylinder", {"radius": 0.03, "length": 0.1}, rng, density=600)
    sc = scene.build_scene(obj)
    assert sc.model.body("object").mass[0] == pytest.approx(obj.mass)
    assert mujoco.mj_name2id(sc.model, mujoco.mjtObj.mjOBJ_JOINT, "object") >= 0
