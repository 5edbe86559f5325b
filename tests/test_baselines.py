"""The static-analysis baseline: GraspIt!-style autograsp and epsilon-quality planner."""
import mujoco
import numpy as np
import pytest

from dyngrasp.sim import arm, episode, objects, quality
from dyngrasp.plan import baselines
from dyngrasp.datasets import dataset
from dyngrasp.datasets.dataset import place
from dyngrasp.sim import actions

GEN = dataset.GenConfig(kind="grasp", n_objects=1, settle_s=0.2)
SMALL = baselines.StaticPlannerConfig(n_samples=60, n_anneal=60)


def _data(placed):
    m = placed.scene.model
    d = mujoco.MjData(m)
    mujoco.mj_setState(m, d, placed.state, mujoco.mjtState.mjSTATE_PHYSICS)
    mujoco.mj_forward(m, d)
    return d


@pytest.fixture(scope="module")
def sphere():
    obj = objects.make_shape("sphere", {"radius": 0.03}, np.random.default_rng(0), density=300)
    return obj, place(obj, (0.0, 0.0), 0.0, GEN)


@pytest.fixture(scope="module")
def cube():
    obj = objects.make_shape("box", {"x": 0.04, "y": 0.04, "z": 0.04}, np.random.default_rng(0), density=400)
    return obj, place(obj, (0.0, 0.0), 0.0, GEN)


@pytest.fixture(scope="module")
def sphere_planner(sphere):
    obj, p = sphere
    return baselines.StaticGraspPlanner(p.scene, p.state, obj)


@pytest.fixture(scope="module")
def sphere_plan(sphere_planner):
    return sphere_planner.plan(np.random.default_rng(3))


def _cube_grasp(cube, **kw):
    _, p = cube
    d = _data(p)
    com = d.body("object").xipos.copy()
    # the grasp centre 3.5 cm above the cube's centre: palm above the top face, the open thumb
    # just touching its side
    pos, quat = actions.wrist_pose(com, [0.0, 0.0, 0.035, 0.0, 0.0, 0.0, 1.0])
    return d, baselines.close_kinematically(p.scene, d, "power", pos, quat, **kw)


def test_autograsp_on_a_centred_cube_stops_several_digits_on_it(cube):
    d, g = _cube_grasp(cube)
    assert g.valid and g.reason == ""
    assert len(g.object_digits) >= 3
    for dg in g.object_digits:
        assert g.stopped_by[dg] == "object"
    fingers = [dg for dg in g.object_digits if dg != "thumb"]
    assert len(fingers) >= 2
    assert all(0.0 < g.stop_q[dg] < 0.9 for dg in fingers)  # stopped well before full closure
    # the little finger misses the 4 cm cube and closes fully
    assert g.stop_q["little"] == 1.0 and g.stopped_by["little"] == ""
    # contacts: inward unit normals, the object's friction as MuJoCo mixes it, tiny penetration
    P, N, mu = g.contacts
    assert len(P) == len(N) == len(mu) == len(g.parts) >= 3
    np.testing.assert_allclose(np.linalg.norm(N, axis=1), 1.0, atol=1e-9)
    com = d.body("object").xipos
    assert np.all(np.einsum("ij,ij->i", N, com - P) > 0)
    assert np.all(mu >= 0.7)
    # the kinematic closure reproduced with mj_forward on the scene's own model has the same
    # contacts, penetrating by a fraction of a millimetre only
    kd = mujoco.MjData(cube[1].scene.model)
    mujoco.mj_setState(cube[1].scene.model, kd, cube[1].state, mujoco.mjtState.mjSTATE_PHYSICS)
    kd.qpos[arm.Arm(cube[1].scene.model).qadr] = arm.joint_values(g.pos, g.quat)
    for j, a in g.joint_angles.items():
        kd.joint(j).qpos[0] = a
    mujoco.mj_forward(cube[1].scene.model, kd)
    Pm, _, _ = quality.mujoco_contacts(cube[1].scene.model, kd)
    Pm = Pm[Pm[:, 2] >= 0.001]
    np.testing.assert_allclose(np.sort(Pm, axis=0), np.sort(P, axis=0), atol=1e-9)
    m = cube[1].scene.model
    table = m.geom("table").id
    hand_obj = [c.dist for c in kd.contact[:kd.ncon] if table not in (c.geom1, c.geom2)]
    assert len(hand_obj) >= len(P) and min(hand_obj) > -0.001


def test_autograsp_leaves_data_and_model_alone(cube):
    _, p = cube
    m = p.scene.model
    contype = m.geom_contype.copy()
    d = _data(p)
    qpos = d.qpos.copy()
    _cube_grasp(cube)
    np.testing.assert_array_equal(m.geom_contype, contype)
    np.testing.assert_array_equal(d.qpos, qpos)


def test_no_contact_below_the_cutoff(cube, sphere_plan):
    _, g = _cube_grasp(cube)
    assert len(g.points) and g.points[:, 2].min() >= 0.001
    assert sphere_plan.contacts[0][:, 2].min() >= 0.001
    # the cut-off is what removes them: raise it and the low contacts go
    _, high = _cube_grasp(cube, min_contact_z=0.03)
    assert len(high.points) < len(g.points)
    assert np.all(high.points[:, 2] >= 0.03)


def test_open_hand_in_the_table_or_object_is_invalid(sphere, cube):
    _, p = sphere
    d = _data(p)
    # beside the sphere, the grasp centre 1 cm above the table: the open thumb reaches ~3 cm below it
    pos, quat = actions.wrist_pose([0.15, 0.0, 0.01], [0, 0, 0, 0, 0.2, 0.0, 1.0])
    g = baselines.close_kinematically(p.scene, d, "power", pos, quat)
    assert not g.valid and g.reason == "open_hand_penetrates_table"
    assert g.max_open_penetration > 0.001 and len(g.points) == 0
    # above the cube, shifted so that the open thumb (4.4 cm behind the grasp centre, toward
    # world +y at phi = 0) goes into its side
    _, pc = cube
    dc = _data(pc)
    pos, quat = actions.wrist_pose(dc.body("object").xipos, [0, -0.03, 0.025, 0, 0, 0, 1.0])
    g = baselines.close_kinematically(pc.scene, dc, "power", pos, quat)
    assert not g.valid and g.reason == "open_hand_penetrates_object"


def test_plan_is_deterministic(sphere):
    obj, p = sphere
    pl = baselines.StaticGraspPlanner(p.scene, p.state, obj, SMALL)
    a = pl.plan(np.random.default_rng(7))
    b = pl.plan(np.random.default_rng(7))
    assert a.gesture == b.gesture and a.q1 == b.q1
    np.testing.assert_array_equal(a.action, b.action)
    np.testing.assert_array_equal(a.contacts[0], b.contacts[0])
    assert a.n_evaluated == b.n_evaluated == a.n_sampled + SMALL.n_anneal
    assert a.n_sampled % SMALL.n_samples == 0 and a.n_sampled <= SMALL.max_samples


def test_too_few_valid_samples_draw_more(sphere):
    obj, p = sphere
    cfg = baselines.StaticPlannerConfig(n_samples=20, n_anneal=0, min_valid_samples=15, max_samples=200)
    plan = baselines.StaticGraspPlanner(p.scene, p.state, obj, cfg).plan(np.random.default_rng(0))
    assert plan.n_valid >= 15 or plan.n_sampled == 200
    assert plan.n_sampled > 20 and plan.n_evaluated == plan.n_sampled


def test_no_valid_pose_gives_an_invalid_plan(sphere):
    obj, p = sphere
    # z far below the table for every sample: nothing is valid
    space = actions.ActionSpace(z=(-0.2, -0.15))
    cfg = baselines.StaticPlannerConfig(n_samples=20, n_anneal=10, action_space=space, max_samples=40)
    plan = baselines.StaticGraspPlanner(p.scene, p.state, obj, cfg).plan(np.random.default_rng(0))
    assert not plan.valid and plan.q1 == 0.0 and not plan.force_closure
    assert plan.n_valid == 0 and plan.n_sampled == 40 and len(plan.contacts[0]) == 0


def test_sphere_plan_is_force_closure_and_its_q1_is_quality_q1(sphere, sphere_planner, sphere_plan):
    plan = sphere_plan
    assert plan.valid and plan.force_closure and plan.q1 > 0
    assert plan.gesture in baselines.StaticPlannerConfig().gestures
    P, N, mu = plan.contacts
    np.testing.assert_array_equal(plan.mu_q1, mu)  # mu=None: MuJoCo's per-contact friction
    assert plan.q1 == quality.q1(P, N, mu, plan.centroid, plan.torque_scale, 8)
    # the reference point is the true centre of mass; the torque scale the sphere's radius
    np.testing.assert_allclose(plan.centroid, _data(sphere[1]).body("object").xipos)
    assert plan.torque_scale == pytest.approx(0.03, rel=1e-6)
    # the action executes the plan: q = 1 and the hand body pose of wrist_pose
    assert plan.action.shape == (7,) and plan.action[6] == 1.0
    pos, quat = actions.wrist_pose(plan.centroid, plan.action)
    np.testing.assert_allclose(pos, plan.pos)
    np.testing.assert_allclose(quat, plan.quat)
    a = baselines.StaticPlannerConfig().action_space
    for k, name in enumerate(("x", "y", "z", "psi", "theta")):
        lo, hi = getattr(a, name)
        assert lo - 1e-12 <= plan.action[k] <= hi + 1e-12
    assert -np.pi <= plan.action[5] < np.pi
    assert set(plan.stop_q) == {"index", "middle", "ring", "little", "thumb"}
    assert plan.plan_time_s > 0 and plan.n_valid >= 10 and plan.n_evaluated == 400


def test_kinematic_state_shows_the_planned_grasp(sphere, sphere_plan):
    _, p = sphere
    d = baselines.kinematic_state(p.scene, p.state, sphere_plan)
    np.testing.assert_allclose(d.body("hand").xpos, sphere_plan.pos, atol=1e-12)
    P, _, _ = quality.mujoco_contacts(p.scene.model, d)
    P = P[P[:, 2] >= 0.001]
    np.testing.assert_allclose(np.sort(P, axis=0), np.sort(sphere_plan.contacts[0], axis=0), atol=1e-9)


def test_plan_executes_in_the_dynamic_episode(sphere, sphere_plan):
    _, p = sphere
    r = episode.run_episode(p.scene, p.state, sphere_plan.centroid, sphere_plan.gesture,
                            sphere_plan.action, np.random.default_rng(0))
    assert r.failure in ("",) + episode.FAILURE_REASONS
    assert r.failure != "infeasible_pregrasp"  # the planner checks the episode's approach
    assert -1.0 <= r.Q <= 1.0


def test_frictionless_q1_is_zero(sphere):
    obj, p = sphere
    pl = baselines.StaticGraspPlanner(p.scene, p.state, obj, SMALL)
    plan = pl.plan(np.random.default_rng(1), mu=0.0)
    assert plan.q1 == 0.0 and not plan.force_closure
    assert plan.valid and len(plan.contacts[0]) > 0  # it touches, it just cannot hold statically
    np.testing.assert_array_equal(plan.mu_q1, 0.0)


def test_q1_grows_with_friction(sphere):
    obj, p = sphere
    pl = baselines.StaticGraspPlanner(p.scene, p.state, obj, SMALL)
    rows = baselines.static_q1_vs_mu(pl, [1.0, 0.1, 0.5], rng_seed=2)
    assert [r["mu"] for r in rows] == [1.0, 0.1, 0.5]
    q = {r["mu"]: r["q1"] for r in rows}
    assert q[1.0] >= q[0.5] >= q[0.1]
    assert q[1.0] > 0
    with pytest.raises(ValueError):
        pl.plan(np.random.default_rng(0), mu=-0.1)
