"""The episode's schedule, the one description both steppers run."""
import numpy as np
import pytest

from dyngrasp.sim import arm
from dyngrasp.sim.episode import EpisodeConfig, REFERENCE_CONFIG
from dyngrasp.sim.episode import schedule as sch


def test_phases_in_order_with_their_rules():
    cfg, dt = EpisodeConfig(), 0.002
    approach_s = sch.approach_seconds(cfg, arm.DEFAULT_ARM, arm.segment_duration)
    grasp = sch.grasp_phases(cfg, dt, approach_s)
    assert [p.name for p in grasp] == [sch.APPROACH, sch.SETTLE, sch.CLOSE_FINGERS, sch.CLOSE_THUMB, sch.HOLD]
    assert all(p.guarded_press and p.check_last and not p.sample for p in grasp)
    assert grasp[2].steps == round(cfg.close_fingers_s / dt)
    lift, hold = sch.lift_phases(cfg, dt, sch.lift_seconds(cfg, arm.DEFAULT_ARM, arm.segment_duration))
    every = sch.check_interval(dt)
    assert every == 5  # 10 ms at the 2 ms timestep
    assert (lift.name, lift.check_last, lift.drop_test_every) == (sch.LIFT, False, every)
    assert (hold.name, hold.check_last, hold.drop_test_every, hold.guarded_press) == (sch.HOLD_LIFTED, True,
                                                                                      every, False)
    pushes = sch.push_phases(REFERENCE_CONFIG, dt)
    assert len(pushes) == 2 * REFERENCE_CONFIG.n_pushes
    assert [p.push for p in pushes[:4]] == [0, -1, 1, -1]
    assert all(p.sample and p.drop_test_at_end and not p.check_last for p in pushes)
    # a drop is seen when it happens: the drop test runs with every honesty check from the lift on
    assert all(p.drop_test_every == every for p in (lift, hold) + pushes)
    assert all(p.check_every == every for p in grasp + (lift, hold) + pushes)


def test_checks_run_at_the_same_instants_whatever_the_timestep():
    """The honesty checks and drop tests are spaced in simulated time: at half the timestep twice the
    steps apart, so both runs of one grasp are checked at the same instants."""
    cfg = EpisodeConfig()
    approach_s = sch.approach_seconds(cfg, arm.DEFAULT_ARM, arm.segment_duration)

    def check_times(dt):
        times, step = [], 0
        for phase in sch.grasp_phases(cfg, dt, approach_s):
            for k in range(phase.steps):
                step += 1
                if step % phase.check_every == 0:
                    times.append(round(step * dt, 9))
        return times

    coarse, fine = check_times(0.002), check_times(0.001)
    assert len(coarse) > 50 and coarse == fine
    assert [sch.check_interval(dt) for dt in (0.004, 0.002, 0.001, 0.0005, 0.02)] == [2, 5, 10, 20, 1]
    with pytest.raises(ValueError, match="positive"):
        sch.check_interval(0.0)


def test_closing_sequence_orders_the_two_closing_phases():
    dt = 0.002
    ff = sch.grasp_phases(EpisodeConfig(), dt, 0.3)
    tf = sch.grasp_phases(EpisodeConfig(closing="thumb_first"), dt, 0.3)
    assert [p.name for p in ff][2:4] == [sch.CLOSE_FINGERS, sch.CLOSE_THUMB]
    assert [p.name for p in tf][2:4] == [sch.CLOSE_THUMB, sch.CLOSE_FINGERS]
    assert sum(p.steps for p in ff) == sum(p.steps for p in tf)
    with pytest.raises(ValueError, match="closing"):
        EpisodeConfig(closing="together")


def test_drop_and_speed_rules():
    cfg, dt = EpisodeConfig(), 0.002
    lift, hold = sch.lift_phases(cfg, dt, 0.6)
    push = sch.push_phases(cfg, dt)[0]
    close = sch.grasp_phases(cfg, dt, 0.3)[2]
    assert sch.drop_failure(push, 0.3) == "dropped_during_push"
    assert sch.drop_failure(lift, 0.01) == "not_lifted" and sch.drop_failure(hold, 0.25) == "dropped_during_lift"
    assert sch.drop_failure(close, 0.05) == "not_lifted"  # flicked away before the lift
    assert sch.speed_failure(0) == sch.LEFT_HAND  # fast and untouched: it has left the hand
    assert sch.speed_failure(2) == "unstable_simulation"  # fast while the hand holds it: an instability


def test_check_and_drop_steps():
    p = sch.Phase("x", 7, check_every=5)
    assert [k for k in range(7) if sch.is_check_step(100 + k, p, k)] == [0, 5, 6]  # every 5th step and the last
    assert all(sch.is_check_step(100 + k, sch.Phase("x", 7), k) for k in range(7))  # by default: every step
    q = sch.Phase("x", 7, check_every=5, check_last=False, drop_test_every=3)
    assert [k for k in range(7) if sch.is_check_step(100 + k, q, k)] == [0, 5]
    assert [k for k in range(7) if sch.is_drop_test_step(q, k)] == [0, 3, 6]
    assert sch.n_steps(1e-4, 0.002) == 1 and p.fraction(6) == 1.0 and sch.Phase("y", 1).fraction(0) == 0.0


def test_outcome_rules():
    cfg = EpisodeConfig()
    assert sch.lift_failure(0.019) == "not_lifted" and sch.lift_failure(0.03) == "dropped_during_lift"
    assert sch.held_after_lift(cfg.lifted_min_rise, False, cfg)
    assert not sch.held_after_lift(cfg.lifted_min_rise - 1e-3, False, cfg)
    assert not sch.held_after_lift(0.3, True, cfg)
    assert sch.push_outcome(0.5) == "" and sch.push_outcome(1.0) == "unstable_push"
    assert sch.episode_quality("", 0.0) == 1.0 and sch.episode_quality("not_lifted", 0.0) == -1.0
    assert sch.episode_quality("unstable_push", 2.0) == pytest.approx(2 * (np.exp(-2) - 0.5))
    assert sch.quality_from_variance(np.inf) == -1.0
    with pytest.raises(ValueError):
        sch.quality_from_variance(-1.0)
    samples = np.array([[0.0, 0.0, 0.0], [0.01, 0.0, 0.0]])  # 1 cm apart along x
    assert sch.position_variance_cm2(samples) == pytest.approx(0.5)


def test_a_scene_at_another_timestep_is_refused():
    from dyngrasp.sim.episode.cpu import check_timestep
    from dyngrasp.sim.scene import SceneConfig, build_scene

    sc = build_scene(None, config=SceneConfig(timestep=0.001))
    assert check_timestep(sc.model, EpisodeConfig(timestep=0.001)) == 0.001
    with pytest.raises(ValueError, match="timestep"):
        check_timestep(sc.model, EpisodeConfig(timestep=0.002))
