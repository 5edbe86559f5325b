import mujoco
import numpy as np
import pytest
import trimesh

from dyngrasp.sim import objects, perception, scene, testsets
from dyngrasp.studies import world

SPECS = [("unseen", i, s) for i, s in enumerate(testsets.UNSEEN_SPECS)] + \
        [("thin", i, s) for i, s in enumerate(testsets.THIN_SPECS)] + \
        [("thin_dev", i, s) for i, s in enumerate(testsets.THIN_DEV_SPECS)]
PRIMITIVES = {"box", "cylinder", "sphere", "capsule", "ellipsoid"}


def _support(g: objects.CollisionGeom, u: np.ndarray) -> float:
    """max over the geom of x . u (the geom's support function), in the object frame."""
    if g.kind == "mesh":
        return float((g.vertices @ u).max())
    R = trimesh.transformations.quaternion_matrix(g.quat)[:3, :3]
    ul = R.T @ u  # the direction in the geom frame
    s = np.asarray(g.size, float)
    c = float(g.pos @ u)
    if g.kind == "box":
        return c + float(np.abs(ul) @ s)
    if g.kind == "sphere":
        return c + s[0]
    if g.kind == "capsule":
        return c + abs(ul[2]) * s[1] + s[0]
    if g.kind == "cylinder":
        return c + abs(ul[2]) * s[1] + s[0] * float(np.hypot(ul[0], ul[1]))
    if g.kind == "ellipsoid":
        return c + float(np.linalg.norm(s * ul))
    raise AssertionError(g.kind)


def _ray_hits(mesh: trimesh.Trimesh, origin, direction) -> np.ndarray:
    """Distances along the ray to every triangle it crosses (Moller-Trumbore; no rtree needed)."""
    o, dvec = np.asarray(origin, float), np.asarray(direction, float)
    v0, v1, v2 = (mesh.vertices[mesh.faces[:, k]] for k in range(3))
    e1, e2 = v1 - v0, v2 - v0
    pvec = np.cross(dvec, e2)
    det = np.einsum("ij,ij->i", e1, pvec)
    ok = np.abs(det) > 1e-18
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    tvec = o - v0
    u = np.einsum("ij,ij->i", tvec, pvec) * inv
    qvec = np.cross(tvec, e1)
    v = (qvec @ dvec) * inv
    t = np.einsum("ij,ij->i", e2, qvec) * inv
    hit = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0)
    return np.sort(t[hit])


def _contains(mesh: trimesh.Trimesh, points) -> np.ndarray:
    """Inside a closed mesh: an odd number of crossings along an oblique ray."""
    d = np.array([0.31, 0.53, 0.79])
    return np.array([len(_ray_hits(mesh, p, d / np.linalg.norm(d))) % 2 == 1 for p in points])


def _geom_bounds(obj) -> np.ndarray:
    e = np.eye(3)
    lo = [min(-_support(g, -e[i]) for g in obj.geoms) for i in range(3)]
    hi = [max(_support(g, e[i]) for g in obj.geoms) for i in range(3)]
    return np.array([lo, hi])


@pytest.fixture(scope="module")
def built():
    return {w: testsets.test_set(w, seed=0) for w in ("unseen", "thin", "thin_dev")}


@pytest.mark.parametrize("which,i,spec", SPECS, ids=[s[0] for _, _, s in SPECS])
def test_object_builds_rests_and_settles(built, which, i, spec):
    name, kind, params = spec
    obj = built[which][i]
    assert obj.name == name
    assert obj.params["test_set"] == which and obj.params["spec_kind"] == kind
    assert all(obj.params[k] == pytest.approx(v) for k, v in params.items())
    assert obj.mass > 0 and np.all(np.linalg.eigvalsh(obj.inertia) > 0)
    # the visual surface is closed and touches the table at z = 0, footprint centred
    assert obj.mesh.is_watertight
    lo, hi = obj.mesh.bounds
    assert abs(lo[2]) < 1e-6
    np.testing.assert_allclose((lo[:2] + hi[:2]) / 2, 0.0, atol=1e-9)
    # collision: MuJoCo primitives or convex meshes, resting on (not in) the table and
    # within a millimetre of the visual surface's bounding box
    for g in obj.geoms:
        assert g.kind in PRIMITIVES or g.kind == "mesh"
        if g.kind == "mesh":
            assert trimesh.Trimesh(g.vertices, g.faces).is_convex, f"{name}: a mesh geom is not convex"
    gb = _geom_bounds(obj)
    assert gb[0, 2] > -1e-3, f"{name}: collision geometry {1000 * -gb[0, 2]:.2f} mm below the table"
    assert np.all(gb[0] > lo - 1e-3) and np.all(gb[1] < hi + 1e-3), f"{name}: geoms {gb} vs mesh {lo, hi}"
    assert 0 <= obj.com[2] < hi[2]
    # compiles and stays where it was put
    sc = scene.build_scene(obj)
    d = sc.new_data()
    p0, q0 = d.body("object").xpos.copy(), d.body("object").xquat.copy()
    scene.settle(sc, d, 0.5)
    assert np.all(np.isfinite(d.qpos))
    assert [w.number for w in d.warning] == [0] * len(d.warning)
    p, q = d.body("object").xpos, d.body("object").xquat
    assert p[2] > -0.005, f"{name} sank into the table ({p[2]} m)"
    assert np.hypot(*(p - p0)[:2]) < 0.05, f"{name} slid or flew away"
    assert abs(p[2] - p0[2]) < 0.005, f"{name} moved vertically by {p[2] - p0[2]} m"
    turned = 2 * np.arccos(min(1.0, abs(float(q0 @ q))))
    assert turned < 0.1, f"{name} fell over (turned {turned:.3f} rad)"


def test_names_unique_and_listed_without_building(built):
    names = sum((testsets.test_set_names(w) for w in ("unseen", "thin", "thin_dev")), [])
    assert len(names) == len(set(names))
    for w in ("unseen", "thin", "thin_dev"):
        assert testsets.test_set_names(w) == [o.name for o in built[w]]
    assert set(testsets.SPEC_DENSITY) <= set(names)  # no density for a spec that does not exist
    assert set(testsets.SPEC_MATERIAL.values()) == set(testsets.MATERIAL_DENSITY)  # each material used, known
    assert all(testsets.spec_density(n) == testsets.MATERIAL_DENSITY[m] for n, m in testsets.SPEC_MATERIAL.items())


def test_unseen_set_composition():
    kinds = [k for _, k, _ in testsets.UNSEEN_SPECS]
    for k in testsets.UNSEEN_KINDS + testsets.THIN_KINDS:
        assert k not in objects.TRAINING_TYPES
    for k in testsets.UNSEEN_KINDS:
        assert kinds.count(k) >= 2, f"fewer than 2 sizes of {k}"
    assert set(objects.TRAINING_TYPES) <= set(kinds)
    assert set(kinds) <= set(testsets.UNSEEN_KINDS) | set(objects.TRAINING_TYPES)


@pytest.mark.parametrize("spec", [s for s in testsets.UNSEEN_SPECS if s[1] in objects.TRAINING_TYPES],
                         ids=lambda s: s[0])
def test_training_type_sizes_outside_training_range(spec):
    name, kind, params = spec
    ranges = objects.DEFAULT_SIZE_RANGES[kind]
    assert set(params) == set(ranges)
    outside = [k for k, v in params.items() if not ranges[k][0] <= v <= ranges[k][1]]
    assert outside, f"{name}: every size inside the training range {ranges}"


def test_unseen_sizes_hand_sized(built):
    for obj in built["unseen"]:
        ext = obj.extents.max()
        if obj.params["spec_kind"] in testsets.UNSEEN_KINDS:
            assert 0.03 <= ext <= 0.12, f"{obj.name}: largest extent {ext} m"
        else:
            assert 0.012 <= ext <= 0.2, f"{obj.name}: largest extent {ext} m"
        assert obj.mass < 0.5


def test_thin_set(built):
    thin = built["thin"]
    kinds = [o.params["spec_kind"] for o in thin]
    assert kinds.count("card") >= 4 and kinds.count("tri_plate") >= 2 and kinds.count("disc") >= 2
    assert {o.params["thickness"] for o in thin if o.kind == "card"} >= {0.001, 0.002, 0.003}
    for o in thin:
        ext = o.extents
        assert ext.min() <= 0.006 + 1e-9, f"{o.name} is {ext.min()} m thick"
        assert ext[2] == pytest.approx(ext.min()), f"{o.name} does not lie flat"
        if o.kind == "card":
            assert 0.05 <= ext.max() <= 0.09
        if o.kind == "tri_plate":
            assert 0.05 <= o.params["side"] <= 0.07 and 0.003 <= o.params["thickness"] <= 0.005
            assert len(o.mesh.vertices) == 6
    coin = next(o for o in thin if o.name.startswith("coin"))
    assert 0.005 <= coin.mass <= 0.008
    plate = next(o for o in thin if o.name.startswith("plate"))
    assert 0.13 <= plate.extents.max() <= 0.15


def test_thin_development_set_mirrors_the_thin_set_with_other_objects():
    """The thin set's development twin: the same kinds, thicknesses and materials, no shared name
    or size, flat on the table; and a development set, not an evaluation set."""
    test, dev = testsets.THIN_SPECS, testsets.THIN_DEV_SPECS
    assert sorted(k for _, k, _ in dev) == sorted(k for _, k, _ in test)
    assert {p["thickness"] for _, k, p in dev if k == "card"} == {p["thickness"] for _, k, p in test if k == "card"}
    assert not {n for n, _, _ in dev} & {n for n, _, _ in test}
    assert not [p for _, _, p in dev] == [p for _, _, p in test] and all(p not in [q for _, _, q in test]
                                                                         for _, _, p in dev)
    for name, kind, _ in dev:  # each material as its test-set counterpart
        twin = next(n for n, k, _ in test if k == kind and n.split("_")[0] == name.split("_")[0])
        assert testsets.spec_density(name) == testsets.spec_density(twin)
    assert "thin_dev" in testsets.DEVELOPMENT_SETS and "thin_dev" not in testsets.SETS
    for o in testsets.test_set("thin_dev"):
        assert o.extents[2] == pytest.approx(o.extents.min()) and o.extents.min() <= 0.006 + 1e-9
        assert o.params["test_set"] == "thin_dev"


def test_same_seed_same_objects():
    for which in ("unseen", "thin"):
        a, b = testsets.test_set(which, seed=3), testsets.test_set(which, seed=3)
        for oa, ob in zip(a, b):
            assert oa.name == ob.name and oa.params == ob.params and oa.mass == ob.mass
            np.testing.assert_array_equal(oa.mesh.vertices, ob.mesh.vertices)
            np.testing.assert_array_equal(oa.com, ob.com)
            for ga, gb in zip(oa.geoms, ob.geoms):
                np.testing.assert_array_equal(ga.pos, gb.pos)
                if ga.vertices is not None:
                    np.testing.assert_array_equal(ga.vertices, gb.vertices)
    # object i depends on (seed, i) only; seeds change resting poses (here the box's)
    i = testsets.test_set_names("unseen").index("box_long_110mm")
    poses = {tuple(np.round(testsets.test_object("unseen", i, s).extents, 6)) for s in range(6)}
    assert len(poses) > 1
    one = testsets.test_object("unseen", i, seed=3)
    np.testing.assert_array_equal(one.mesh.vertices, testsets.test_set("unseen", seed=3)[i].mesh.vertices)


def test_bad_kind_and_bad_sizes():
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="unknown unseen shape kind 'donut'.*torus"):
        testsets.unseen_shape("donut", {"major_radius": 0.03}, rng)
    with pytest.raises(ValueError, match="unknown unseen shape kind 'box'"):
        testsets.unseen_shape("box", {"x": 0.03, "y": 0.03, "z": 0.03}, rng)
    with pytest.raises(ValueError, match="unknown thin shape kind"):
        testsets.thin_shape("torus", {"major_radius": 0.03, "minor_radius": 0.01}, rng)
    bad = [("torus", {"major_radius": 0.03, "minor_radius": -0.01}, "positive number"),
           ("cone", {"radius": 0.0, "height": 0.05}, "positive number"),
           ("cone", {"radius": float("nan"), "height": 0.05}, "positive number"),
           ("cone", {"radius": 0.03}, "missing: \\['height'\\]"),
           ("cone", {"radius": 0.03, "height": 0.05, "colour": 1.0}, "unexpected: \\['colour'\\]"),
           ("torus", {"major_radius": 0.01, "minor_radius": 0.02}, "smaller than major_radius"),
           ("l_block", {"long": 0.08, "short": 0.02, "width": 0.03, "thickness": 0.02}, "width < short"),
           ("l_block", {"long": 0.04, "short": 0.08, "width": 0.02, "thickness": 0.02}, "short <= long"),
           ("mug", {"radius": 0.03, "height": 0.06, "wall": 0.04, "bottom": 0.005}, "thinner than its radius"),
           ("mug", {"radius": 0.03, "height": 0.06, "wall": 0.003, "bottom": 0.07}, "thinner than its height"),
           ("mug", {"radius": 0.03, "height": 0.06, "wall": 0.0005, "bottom": 0.005}, "must be at least"),
           ("hex_prism", {"side": 15.0, "length": 80.0}, "millimetres")]
    for kind, params, msg in bad:
        with pytest.raises(ValueError, match=msg):
            testsets.unseen_shape(kind, params, rng)
    with pytest.raises(ValueError, match="density"):
        testsets.unseen_shape("cone", {"radius": 0.03, "height": 0.05}, rng, density=-1.0)
    with pytest.raises(ValueError, match="thickness"):
        testsets.thin_shape("disc", {"radius": 0.012, "thickness": 0.0001}, rng)


def test_unknown_set_and_ycb_names():
    for f in (testsets.test_set, testsets.test_set_names):
        with pytest.raises(ValueError, match="unseen, thin, ycb"):
            f("train")
    names = testsets.test_set_names("ycb")
    assert len(names) == 50 and len(set(names)) == 50 and names == objects.ycb_test50()
    with pytest.raises(IndexError):
        testsets.test_object("thin", len(testsets.THIN_SPECS))


def test_ycb_object_from_the_set():
    names = testsets.test_set_names("ycb")
    obj = testsets.test_object("ycb", 0, seed=7)
    assert obj.name == names[0]
    assert obj.params["test_set"] == "ycb" and obj.params["ycb"] == names[0]
    ref = objects.load_ycb(names[0])  # the most probable resting pose, whatever the seed
    np.testing.assert_array_equal(obj.mesh.vertices, ref.mesh.vertices)


def test_torus_capsule_ring():
    obj = testsets.unseen_shape("torus", {"major_radius": 0.03, "minor_radius": 0.01},
                                np.random.default_rng(0))
    assert [g.kind for g in obj.geoms] == ["capsule"] * testsets.TORUS_CAPSULES
    assert all(g.size[0] == pytest.approx(0.01) for g in obj.geoms)
    centres = np.array([g.pos for g in obj.geoms])
    np.testing.assert_allclose(centres[:, 2], 0.01)  # the centre circle is at z = minor radius
    rad = np.hypot(centres[:, 0], centres[:, 1])
    assert np.all(np.abs(rad - 0.03) < 0.001)
    assert not _contains(obj.mesh, [[0.0, 0.0, 0.01]])[0]  # the hole
    assert obj.mass == pytest.approx(600 * 2 * np.pi**2 * 0.03 * 0.01**2, rel=0.03)


def test_mug_is_hollow():
    p = {"radius": 0.04, "height": 0.09, "wall": 0.004, "bottom": 0.006}
    mug = testsets.unseen_shape("mug", p, np.random.default_rng(0), density=1000.0)
    assert [g.kind for g in mug.geoms] == ["cylinder"] + ["box"] * testsets.MUG_WALL_BOXES
    # nothing on the axis between the bottom and the rim: a ray down the middle reaches the bottom
    z = np.linspace(p["bottom"] + 0.001, p["height"], 30)
    axis = np.column_stack([np.zeros_like(z), np.zeros_like(z), z])
    assert not _contains(mug.mesh, axis).any()
    assert _contains(mug.mesh, [[p["radius"] - p["wall"] / 2, 0.0, 0.05], [0.0, 0.0, p["bottom"] / 2]]).all()
    t = _ray_hits(mug.mesh, [5e-4, 3e-4, 0.2], [0.0, 0.0, -1.0])  # just off the axis (a fan vertex)
    assert 0.2 - t[0] == pytest.approx(p["bottom"], abs=1e-9)
    # mass of the wall and bottom only, far below the full cylinder's
    solid = 1000 * (np.pi * 0.04**2 * 0.006 + np.pi * (0.04**2 - 0.036**2) * 0.084)
    assert mug.mass == pytest.approx(solid, rel=1e-9)
    assert mug.com[2] < p["height"] / 2
    # in the scene: the collision geoms and the depth camera also see down to the bottom
    sc = scene.build_scene(mug)
    d = sc.new_data()
    scene.settle(sc, d, 0.2)
    geomid = np.zeros(1, np.int32)
    groups = np.array([0, 0, 0, 1, 0, 0], np.uint8)  # the collision geoms only
    dist = mujoco.mj_ray(sc.model, d, np.array([0.0, 0.0, 0.3]), np.array([0.0, 0.0, -1.0]), groups, 1,
                         -1, geomid)
    assert 0.3 - dist == pytest.approx(p["bottom"], abs=2e-4)
    with perception.DepthCamera(sc) as cam:
        depth = cam.render(d)
    h, w = depth.shape
    centre = depth[h // 2 - 2:h // 2 + 2, w // 2 - 2:w // 2 + 2]
    np.testing.assert_allclose(centre, sc.config.camera.height - p["bottom"], atol=5e-4)


def test_flat_pieces_are_flat():
    rng = np.random.default_rng(0)
    tri = testsets.thin_shape("tri_plate", {"side": 0.06, "thickness": 0.004}, rng)
    assert tri.extents[2] == pytest.approx(0.004)
    assert tri.yaw_symmetry == pytest.approx(np.pi / 3)
    coin = testsets.thin_shape("disc", {"radius": 0.012, "thickness": 0.002}, rng, density=7000.0)
    assert coin.yaw_symmetry is None and coin.geoms[0].kind == "cylinder"
    np.testing.assert_allclose(coin.geoms[0].pos, [0, 0, 0.001], atol=1e-12)
    block = testsets.unseen_shape("l_block", {"long": 0.08, "short": 0.05, "width": 0.02, "thickness": 0.02},
                                  rng)
    assert block.mesh.volume == pytest.approx((0.08 * 0.02 + 0.02 * 0.03) * 0.02)
    lo = np.r_[block.mesh.bounds[0, :2], 0.0]
    assert list(_contains(block.mesh, [lo + [0.05, 0.04, 0.01], lo + [0.05, 0.01, 0.01]])) == [False, True]


def test_absurd_sizes_are_refused_with_the_units_named():
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match=r"largest extent 2 m > 0.6 m \(sizes are in metres, not millimetres\)"):
        testsets.unseen_shape("cone", {"radius": 1.0, "height": 0.05}, rng)
    with pytest.raises(ValueError, match=r"largest extent .* m < 0.003 m \(sizes are in metres\)"):
        testsets.thin_shape("disc", {"radius": 0.001, "thickness": 0.001}, rng)
    assert objects.extent_problem([0.05, 0.04, 0.01]) is None
