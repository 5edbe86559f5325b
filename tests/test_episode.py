import dataclasses

import mujoco
import numpy as np
import pytest

from dyngrasp.sim import episode, objects, scene
from dyngrasp.config import load_params
from dyngrasp.datasets.dataset import GenConfig
from dyngrasp.datasets.dataset import place
from dyngrasp.datasets.dataset import GenConfig
from dyngrasp.sim import actions


@pytest.fixture(scope="module")
def cfg():
    return GenConfig.from_params(load_params(), "grasp")


@pytest.fixture(scope="module")
def sphere(cfg):
    obj = objects.make_shape("sphere", {"radius": 0.03}, np.random.default_rng(0), density=300)
    return place(obj, (0.0, 0.0), 0.0, cfg)


# a grasp of the 3 cm sphere that holds through the pushes (found by sampling, kept as a
# regression case: it must keep working for every push seed below)
GOOD_SPHERE_ACTION = [0.0, -0.01, 0.0, 0.0, 0.2, 0.0, 0.8]


def test_quality_formula():
    assert episode.quality_from_variance(0.0) == pytest.approx(1.0)
    assert episode.quality_from_variance(np.inf) == -1.0
    assert episode.quality_from_variance(1.0) == pytest.approx(episode.Q_SUCCESS_THRESHOLD)
    assert episode.Q_SUCCESS_THRESHOLD == pytest.approx(2 * (np.exp(-1) - 0.5))
    xs = np.linspace(0, 20, 50)
    qs = [episode.quality_from_variance(x) for x in xs]
    assert np.all(np.diff(qs) < 0) and min(qs) > -1 and max(qs) <= 1
    with pytest.raises(ValueError):
        episode.quality_from_variance(-0.1)


def test_orientation_convention():
    R = actions.hand_orientation(0.0, 0.0, np.pi / 2)
    np.testing.assert_allclose(R, np.eye(3), atol=1e-12)  # phi = pi/2: fingers along world +x
    R = actions.hand_orientation(0.0, 0.0, 0.0)
    np.testing.assert_allclose(R[:, 1], [1, 0, 0], atol=1e-12)  # knuckle line along world +x
    R = actions.hand_orientation(0.0, 0.3, np.pi / 2)
    assert R[2, 0] < 0  # positive theta tips the fingers (hand x) down
    R = actions.hand_orientation(0.1, -0.05, 1.0)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)


def test_reference_point_is_the_model_site(sphere):
    m = sphere.scene.model
    np.testing.assert_allclose(m.site("grasp_center").pos, actions.GRASP_CENTER_LOCAL)
    d = mujoco.MjData(m)
    u = [0.01, -0.02, 0.015, 0.1, 0.2, 0.7, 0.5]
    pos, quat = actions.wrist_pose(sphere.centroid, u)
    scene.set_wrist_pose(m, d, pos, quat, teleport=True)
    np.testing.assert_allclose(d.site("grasp_center").xpos, sphere.centroid + u[:3], atol=1e-9)


def test_bad_actions(sphere, cfg):
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="7 values"):
        episode.run_episode(sphere.scene, sphere.state, sphere.centroid, "power", [0, 0, 0], rng)
    with pytest.raises(ValueError, match="q must be in"):
        episode.run_episode(sphere.scene, sphere.state, sphere.centroid, "power", [0] * 6 + [1.5], rng)
    with pytest.raises(ValueError, match="unknown gesture"):
        episode.run_episode(sphere.scene, sphere.state, sphere.centroid, "fist", [0] * 7, rng)
    with pytest.raises(ValueError, match="timestep"):
        episode.EpisodeConfig(timestep=0.5)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_known_good_grasp_succeeds(sphere, cfg, seed):
    r = episode.run_episode(sphere.scene, sphere.state, sphere.centroid, sphere.gesture,
                            GOOD_SPHERE_ACTION, np.random.default_rng(seed), cfg.episode)
    assert r.success, (r.failure, r.detail, r.x_cm2)
    assert r.lifted and r.lift_rise_m > 0.25
    assert r.Q > episode.Q_SUCCESS_THRESHOLD and r.x_cm2 < 1.0


def test_closing_on_air_fails(sphere, cfg):
    u = [0.0, 0.0, 0.15, 0.0, 0.2, 0.0, 1.0]  # 15 cm above the object
    r = episode.run_episode(sphere.scene, sphere.state, sphere.centroid, sphere.gesture, u,
                            np.random.default_rng(0), cfg.episode)
    assert not r.success and r.failure == "not_lifted" and r.Q == -1.0


def test_episode_is_deterministic(sphere, cfg):
    u = [0.005, -0.01, 0.0, 0.05, 0.25, 0.3, 0.7]
    rnd = episode.Randomization(1.1, 0.9, 0.95)
    a = episode.run_episode(sphere.scene, sphere.state, sphere.centroid, "power", u,
                            np.random.default_rng(7), cfg.episode, rnd).as_row()
    b = episode.run_episode(sphere.scene, sphere.state, sphere.centroid, "power", u,
                            np.random.default_rng(7), cfg.episode, rnd).as_row()
    a.pop("wall_time_s"), b.pop("wall_time_s")
    assert a == b


def test_randomization_is_restored(sphere, cfg):
    m = sphere.scene.model
    before = (m.geom_friction.copy(), m.body_mass.copy(), m.actuator_forcerange.copy())
    episode.run_episode(sphere.scene, sphere.state, sphere.centroid, "power", GOOD_SPHERE_ACTION,
                        np.random.default_rng(0), cfg.episode, episode.Randomization(1.2, 0.8, 0.8))
    np.testing.assert_array_equal(before[0], m.geom_friction)
    np.testing.assert_array_equal(before[1], m.body_mass)
    np.testing.assert_array_equal(before[2], m.actuator_forcerange)


def test_penetration_is_a_failure_not_a_success(sphere, cfg):
    strict = dataclasses.replace(cfg.episode, penetration_tol=1e-6)
    r = episode.run_episode(sphere.scene, sphere.state, sphere.centroid, sphere.gesture,
                            GOOD_SPHERE_ACTION, np.random.default_rng(0), strict)
    assert not r.success and r.failure == "penetration" and r.Q == -1.0
    assert "penetration" in r.detail


def test_nan_is_a_failure_not_a_crash(sphere, cfg):
    def poison(phase, m, d):
        if phase == "lift":
            d.qvel[0] = np.nan

    r = episode.run_episode(sphere.scene, sphere.state, sphere.centroid, sphere.gesture,
                            GOOD_SPHERE_ACTION, np.random.default_rng(0), cfg.episode, recorder=poison)
    assert not r.success and r.failure == "unstable_simulation"


def test_pregrasp_collision_is_infeasible(sphere, cfg):
    u = [0.0, 0.0, -0.12, 0.0, 0.0, 0.0, 0.5]  # pre-grasp pose inside the table
    r = episode.run_episode(sphere.scene, sphere.state, sphere.centroid, sphere.gesture, u,
                            np.random.default_rng(0), cfg.episode)
    assert r.failure == "infeasible_pregrasp" and r.n_steps == 0


@pytest.mark.parametrize("card,action", [(0, 18), (1, 42), (2, 6)])
def test_card_grasp_does_not_depend_on_the_timestep(card, action):
    """Card grasps of the hand stage's study (params.yaml hand_study.seed + 2) that lift and hold a
    1 mm card at the dataset timestep do the same at half of it (on each of the study's first three
    cards, its first such grasp; of all its successes on them 63 % keep the label, `metrics/hand.json`
    gives the whole study's rate)."""
    from dyngrasp import config
    from dyngrasp.studies import hand_study

    params = config.load_params()
    cfg = GenConfig.from_params(params, "grasp")
    seed = params["hand_study"]["seed"] + 2
    fast = hand_study.card_grasp(cfg, card, action, seed)
    half = hand_study.card_grasp(cfg, card, action, seed, timestep=cfg.episode.timestep / 2)
    assert fast.success and half.success, (fast.failure, half.failure)


class _Kick:
    """Recorder: on the ``at``-th step of ``phase`` move the object out of the hand and throw it
    sideways at ``speed`` m/s."""

    def __init__(self, phase, at, speed=25.0):
        self.phase, self.at, self.speed, self.k, self.step = phase, at, speed, 0, None
        self.calls = 0

    def __call__(self, phase, m, d):
        self.calls += 1
        if phase == self.phase:
            self.k += 1
            if self.k == self.at:  # out of the hand: 15 cm sideways, flying on
                adr, dof = m.jnt_qposadr[m.joint("object").id], m.jnt_dofadr[m.joint("object").id]
                d.qpos[adr] += 0.15
                d.qvel[dof:dof + 3] = [self.speed, 0.0, 0.0]
                self.step = self.calls


def test_a_drop_during_the_push_ends_the_episode_at_once(sphere, cfg):
    """An object thrown out of the hand in the first push is ``dropped_during_push`` within one check
    interval, never ``unstable_simulation``, though it flies faster than the speed check allows."""
    kick = _Kick("push", at=2)
    r = episode.run_episode(sphere.scene, sphere.state, sphere.centroid, sphere.gesture,
                            GOOD_SPHERE_ACTION, np.random.default_rng(0), cfg.episode, recorder=kick)
    assert r.failure == "dropped_during_push" and r.lifted and not r.success
    assert kick.step is not None and r.n_steps - kick.step <= episode.schedule.check_interval(cfg.episode.timestep)


def test_a_drop_during_the_lift_is_seen_when_it_happens(sphere, cfg):
    kick = _Kick("hold_lifted", at=3)
    r = episode.run_episode(sphere.scene, sphere.state, sphere.centroid, sphere.gesture,
                            GOOD_SPHERE_ACTION, np.random.default_rng(0), cfg.episode, recorder=kick)
    assert r.failure == "dropped_during_lift" and r.lift_rise_m > 0.2
    assert r.n_steps - kick.step <= episode.schedule.check_interval(cfg.episode.timestep)


def test_speed_in_the_hand_is_an_instability(sphere, cfg):
    """The speed limit exceeded while the hand still touches the object (the object stays where the
    hand holds it; the check runs before the contacts are recomputed) is a real instability."""

    class AtCheck(_Kick):
        def __call__(self, phase, m, d):
            self.calls += 1
            if phase == "hold_lifted" and self.step is None and self.calls % episode.schedule.check_interval(cfg.episode.timestep) == 0:
                dof = m.jnt_dofadr[m.joint("object").id]
                d.qvel[dof:dof + 3] = [self.speed, 0.0, 0.0]
                self.step = self.calls

    r = episode.run_episode(sphere.scene, sphere.state, sphere.centroid, sphere.gesture,
                            GOOD_SPHERE_ACTION, np.random.default_rng(0), cfg.episode, recorder=AtCheck("", 0))
    assert r.failure == "unstable_simulation" and "object speed" in r.detail and "out of the hand" not in r.detail


# grasps of a 3 x 2.5 x 2 cm, 7.5 g box (a small object: the precision gesture by the rule) that hold;
# found by trying 100 plausible actions with each gesture (seed [1, j]): 24 medium wrap, 20 power and
# 3 precision grasps held, and 23, 15 and 2 of them also at half the timestep
SMALL_BOX_GRASPS = [
    ("medium_wrap", 28, [0.0033, 0.003, 0.0069, 0.0993, 0.2925, -0.0915, 0.9697]),
    ("medium_wrap", 40, [0.0027, -0.0043, -0.0066, -0.0856, 0.2706, -0.0415, 0.885]),
    ("power", 40, [0.0027, -0.0043, -0.0066, -0.0856, 0.2706, -0.0415, 0.885]),
    ("medium_wrap", 70, [-0.0006, 0.005, 0.0073, -0.0618, 0.2776, -0.0523, 0.8964]),
    ("precision", 94, [-0.0027, -0.003, -0.0028, -0.0356, 0.3441, 0.1864, 0.9521]),
]


@pytest.fixture(scope="module")
def small_box(cfg):
    obj = objects.make_shape("box", {"x": 0.03, "y": 0.025, "z": 0.02}, np.random.default_rng(0), density=500)
    half = dataclasses.replace(cfg, episode=dataclasses.replace(cfg.episode, timestep=cfg.episode.timestep / 2))
    return obj, place(obj, (0.0, 0.0), 0.0, cfg), place(obj, (0.0, 0.0), 0.0, half), half.episode


@pytest.mark.parametrize("gesture,seed,action", SMALL_BOX_GRASPS)
def test_small_object_label_does_not_depend_on_the_timestep(small_box, cfg, gesture, seed, action):
    """A fixed set of small-object grasps keeps its label (success, x within 1 cm^2) at half the timestep."""
    obj, p, ph, half_ep = small_box
    assert p.gesture == "precision" and max(obj.extents) <= 0.03
    a = episode.run_episode(p.scene, p.state, p.centroid, gesture, action, np.random.default_rng(seed), cfg.episode)
    b = episode.run_episode(ph.scene, ph.state, ph.centroid, gesture, action, np.random.default_rng(seed), half_ep)
    assert a.success and b.success, (a.failure, b.failure)
    assert abs(a.x_cm2 - b.x_cm2) < 0.5
