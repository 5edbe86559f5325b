"""The arm that carries the hand: joint mapping, speed and force limits, the guarded descent."""
import mujoco
import numpy as np
import pytest

from dyngrasp.sim import arm, episode, scene
from dyngrasp.studies import hand_study
from dyngrasp.sim import actions
from dyngrasp.datasets import dataset


def test_joint_values_round_trip():
    """(x, y, z, yaw, pitch, roll) reproduce the pose, also for the episode's orientations."""
    rng = np.random.default_rng(0)
    sc = scene.build_scene(None)
    m, d = sc.model, sc.new_data()
    for _ in range(20):
        psi, theta, phi = rng.uniform(-0.2, 0.2), rng.uniform(-0.1, 0.6), rng.uniform(-np.pi / 2 + 0.01, np.pi)
        R = actions.hand_orientation(psi, theta, phi)
        q = np.zeros(4)
        mujoco.mju_mat2Quat(q, R.ravel())
        pos = rng.uniform(-0.1, 0.1, 3) + [0, 0, 0.2]
        v = arm.joint_values(pos, q)
        np.testing.assert_allclose(v[3:], [phi - np.pi / 2, theta, psi], atol=1e-9)  # yaw, pitch, roll
        scene.set_wrist_pose(m, d, pos, q, teleport=True)
        np.testing.assert_allclose(d.body("hand").xpos, pos, atol=1e-12)
        np.testing.assert_allclose(d.body("hand").xmat.reshape(3, 3), R, atol=1e-9)


def test_segment_duration_respects_speed_and_acceleration():
    cfg = arm.ArmConfig()
    for dist in (0.01, 0.1, 0.3, 1.0):
        T = arm.segment_duration(dist, cfg)
        s = np.linspace(0, 1, 2001)
        p = np.array([arm.min_jerk(x)[0] for x in s]) * dist
        v = np.gradient(p, s * T)
        a = np.gradient(v, s * T)
        assert v.max() <= cfg.max_speed * 1.001
        assert np.abs(a).max() <= cfg.max_accel * 1.01
    # a 30 cm lift at the Gen3's 0.5 m/s takes at least 1.875 * 0.3 / 0.5 s
    assert arm.segment_duration(0.3, cfg) >= 1.125


def test_bad_arm_config():
    with pytest.raises(ValueError, match="guard_force"):
        arm.ArmConfig(guard_force=50.0)
    with pytest.raises(ValueError, match="max_speed"):
        arm.ArmConfig(max_speed=0.0)


def test_wrist_force_is_bounded_and_the_guard_stops_on_contact():
    """Driven 3 cm into the table, the unguarded arm pushes with its force limit at most; the
    guarded descent stops at contact and then presses with the guard force only."""
    cfg = arm.ArmConfig()
    free = hand_study.guarded_descent_trace(guard=False)
    assert free.force_n.max() <= np.sqrt(3) * cfg.force_limit + 1e-6
    assert free.force_n.iloc[-50:].mean() > 0.9 * cfg.force_limit  # it does push as hard as it can
    guarded = hand_study.guarded_descent_trace(guard=True)
    assert guarded.stopped.any()
    stop = guarded.index[guarded.stopped][0]
    # the palm rests on the table (its surface is the hand frame's origin), not pushed into it
    assert guarded.palm_z_m.min() > -0.001
    assert guarded.speed_m_s.max() <= cfg.max_speed * 1.05
    # after the stop it presses with the guard force at most (less while the open thumb, resting on
    # its nail, still folds under it: its extensor is force-limited), and it does press
    late = guarded.force_n.iloc[-50:].mean()
    assert 0.3 * cfg.guard_force < late <= 1.1 * cfg.guard_force
    assert guarded.t_s[stop] < free.t_s.iloc[-1]
    summary = hand_study.arm_summary(guarded, free, cfg)  # the hand stage's metrics["arm"]
    assert summary["guard_stop_t_s"] == guarded.t_s[stop]
    assert summary["guarded_final_force_n"] == pytest.approx(late)  # the last 0.1 s = 50 steps of 2 ms
    assert summary["max_speed_m_s"] == guarded.speed_m_s.max() <= summary["speed_limit_m_s"] * 1.05
    assert summary["unguarded_max_force_n"] == free.force_n.max()


def test_episode_moves_within_the_speed_limit():
    """In an episode the wrist never moves faster than the arm's Cartesian speed limit."""
    from dyngrasp.sim import objects
    from dyngrasp.studies import probes
    from dyngrasp.datasets.dataset import GenConfig

    rng = np.random.default_rng(3)
    obj = objects.make_shape("box", {"x": 0.05, "y": 0.04, "z": 0.05}, rng, density=500.0)
    cfg = GenConfig(kind="grasp", n_objects=1, settle_s=0.2)
    p = dataset.place(obj, (0.0, 0.0), 0.3, cfg)
    speeds = []

    def rec(phase, m, d):
        speeds.append(np.linalg.norm(d.qvel[arm.Arm(m).vadr[:3]]))
    r = episode.run_episode(p.scene, p.state, p.centroid, p.gesture, [0, 0, 0, 0, 0.3, p.phi0, 0.8],
                            np.random.default_rng(1), cfg.episode, recorder=rec)
    assert r.lifted
    assert max(speeds) <= cfg.scene.arm.max_speed * 1.05


def test_wrist_force_norm_is_the_norm_of_the_wrist_force():
    sc = scene.build_scene(None)
    m, d = sc.model, sc.new_data()
    A = arm.Arm(m)
    for _ in range(20):
        mujoco.mj_step(m, d)
    d.actuator_force[A.wrist_act] = [3.0, -4.0, 12.5]
    assert A.wrist_force_norm(d) == np.linalg.norm(A.wrist_force(d))
