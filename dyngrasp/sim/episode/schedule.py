"""The episode's schedule, written once: its phases (durations, when the honesty checks and the drop
tests run, when the object's position is sampled) and its outcome rules. Both steppers run it: MuJoCo
on the CPU (:mod:`dyngrasp.sim.episode.cpu`) and B worlds at once on MuJoCo Warp
(:mod:`dyngrasp.sim.episode.mjwarp`); a change to a phase or a rule is an edit here.

The episode (SI units):

1. **grasp** -- ``approach`` (a guarded straight-line descent from ``pregrasp_height`` above the
   grasp pose: when the wrist force exceeds the arm's ``guard_force`` the arm stops and from then on
   only presses with that force), ``settle``, ``close_fingers`` (the four fingers ramp from q = 0 to
   the action's q along a minimum-jerk profile), ``close_thumb`` (then the thumb), ``hold``. With
   ``early_exit``, a hand that touches nothing at the end of the grasp has ``not_lifted`` it.
2. **lift** -- ``lift`` (``lift_height`` straight up from where the arm holds the hand) and
   ``hold_lifted``; the object must have risen ``lifted_min_rise`` and stayed within
   ``drop_distance`` of its grasp pose in the wrist frame.
3. **push** -- for each of the ``n_pushes`` random forces: ``push`` (the force on the object's centre
   of mass) and ``rest``; the object's position in the wrist frame is sampled every step. The trace of
   its covariance is ``x`` (cm^2): ``x < 1 cm^2`` is a success, else ``unstable_push``.

Honesty checks (non-finite state, solver warnings, object speed, hand-object penetration) run every
:data:`CHECK_PERIOD_S` of simulated time (:func:`check_interval` steps: 5 at the 2 ms timestep), and on
a phase's last step where :attr:`Phase.check_last` says so. The period is one of simulated time, not
of steps, so that an episode at half the timestep is checked at the same instants: a check every
fixed number of steps samples a transient (the deepest penetration of a closing finger) twice as
often at half the timestep, and the label would then depend on the step through the sampling.

**A drop ends the episode when it happens.** From the lift on, the drop test (the object further than
``drop_distance`` from its grasp pose in the wrist frame) runs every :data:`CHECK_PERIOD_S`, so a
dropped object is reported as ``dropped_during_lift`` or ``dropped_during_push`` within 10 ms of
leaving the hand (:func:`drop_failure`). An object that is faster than ``max_speed`` while no part of
the hand touches it has left the hand too (a 3 g object pushed by 5 N reaches 20 m/s within 25 ms of
flight): that is a drop, not an instability (:func:`speed_failure`). ``unstable_simulation`` is kept
for real instabilities: a non-finite state, a MuJoCo warning, or an exploding speed of an object that
the hand still touches.

**Closing sequence.** Table 1 gives every joint as a function of one q; the episode ramps the four
fingers first, then the thumb (``EpisodeConfig.closing = "fingers_first"``), a choice measured
against ``"thumb_first"`` on the development set by the hand stage
(:func:`dyngrasp.studies.hand_study.closing_sequence`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

CHECK_PERIOD_S = 0.01  # simulated time between honesty checks and drop tests (warnings are counted, so none is missed)
NEVER_LIFTED_RISE_M = 0.02  # an object that rose less than this was never lifted (more: it was dropped)
SUCCESS_VARIANCE_CM2 = 1.0  # success: x below this (the object moves less than 1 cm RMS)
Q_SUCCESS_THRESHOLD = 2.0 * (np.exp(-SUCCESS_VARIANCE_CM2) - 0.5)

# the phase names (what a recorder sees)
APPROACH, SETTLE, CLOSE_FINGERS, CLOSE_THUMB, HOLD = "approach", "settle", "close_fingers", "close_thumb", "hold"
LIFT, HOLD_LIFTED, PUSH, REST = "lift", "hold_lifted", "push", "rest"
PHASE_NAMES = (APPROACH, SETTLE, CLOSE_FINGERS, CLOSE_THUMB, HOLD, LIFT, HOLD_LIFTED, PUSH, REST)

FAILURE_REASONS = (
    "infeasible_pregrasp",  # the hand collides with table or object before the approach
    "not_lifted",  # the object did not come up with the hand
    "dropped_during_lift",
    "dropped_during_push",
    "unstable_push",  # held, but the pushes moved it more than 1 cm RMS
    "penetration",  # hand and object interpenetrate: a grasp that would only hold by it
    "unstable_simulation",  # NaN, a MuJoCo warning or an exploding velocity
    "perception_failed",  # the object could not be found in the depth image
)
CHECK_FAILURES = ("unstable_simulation", "penetration")  # what the honesty checks report
LEFT_HAND = "left_hand"  # what the speed check reports for a fast object that the hand does not touch
CLOSING_SEQUENCES = ("fingers_first", "thumb_first")


@dataclass(frozen=True)
class Phase:
    """One phase of the episode: ``steps`` simulation steps of the stepper's action for ``name``."""

    name: str
    steps: int
    check_every: int = 1  # the honesty checks run after every so many steps of the episode (:func:`check_interval`)
    check_last: bool = True  # the honesty checks run on the last step too (not only every ``check_every``)
    guarded_press: bool = False  # after the guard tripped, the arm presses with the guard force each step
    drop_test_every: int = 0  # every so many steps (from the first), the drop test (early exit only)
    drop_test_at_end: bool = False  # the drop test after the last step (early exit only)
    sample: bool = False  # the object's position in the wrist frame is sampled after every step
    push: int = -1  # the index of the push force applied during the phase (-1: none)

    def fraction(self, k: int) -> float:
        """Where step ``k`` of the phase lies along it, 0 to 1 (the argument of its ramps)."""
        return k / max(self.steps - 1, 1)


def n_steps(seconds: float, dt: float) -> int:
    """Steps of a phase lasting ``seconds`` at timestep ``dt`` (at least one)."""
    return max(1, int(round(seconds / dt)))


def check_interval(dt: float) -> int:
    """Steps between honesty checks and drop tests at timestep ``dt``: :data:`CHECK_PERIOD_S` of
    simulated time (at least one step)."""
    if not dt > 0:
        raise ValueError(f"timestep must be positive, got {dt}")
    return max(1, int(round(CHECK_PERIOD_S / dt)))


def approach_seconds(cfg, arm_cfg, segment_duration) -> float:
    """The approach's duration: the configured one, or longer where the arm's limits need it."""
    return max(cfg.approach_s, segment_duration(cfg.pregrasp_height, arm_cfg))


def lift_seconds(cfg, arm_cfg, segment_duration) -> float:
    """The lift's duration: the configured one, or longer where the arm's limits need it."""
    return max(cfg.lift_s, segment_duration(cfg.lift_height, arm_cfg))


def closing_phases(cfg, dt: float) -> tuple[Phase, Phase]:
    """The two closing phases in the order of ``cfg.closing`` (:data:`CLOSING_SEQUENCES`)."""
    if cfg.closing not in CLOSING_SEQUENCES:
        raise ValueError(f"unknown closing sequence {cfg.closing!r}; expected one of {', '.join(CLOSING_SEQUENCES)}")
    every = check_interval(dt)
    fingers = Phase(CLOSE_FINGERS, n_steps(cfg.close_fingers_s, dt), check_every=every, guarded_press=True)
    thumb = Phase(CLOSE_THUMB, n_steps(cfg.close_thumb_s, dt), check_every=every, guarded_press=True)
    return (fingers, thumb) if cfg.closing == "fingers_first" else (thumb, fingers)


def grasp_phases(cfg, dt: float, approach_s: float) -> tuple[Phase, ...]:
    """Approach, settle, the two closing phases (:func:`closing_phases`), hold."""
    every = check_interval(dt)
    approach = tuple(Phase(name, n_steps(s, dt), check_every=every, guarded_press=True)
                     for name, s in ((APPROACH, approach_s), (SETTLE, cfg.settle_after_approach_s)))
    return approach + closing_phases(cfg, dt) + (Phase(HOLD, n_steps(cfg.hold_s, dt), check_every=every,
                                                       guarded_press=True),)


def lift_phases(cfg, dt: float, lift_s: float) -> tuple[Phase, ...]:
    """Lift (no last-step check) and hold lifted, both with a drop test every :data:`CHECK_PERIOD_S`."""
    every = check_interval(dt)
    return (Phase(LIFT, n_steps(lift_s, dt), check_every=every, check_last=False, drop_test_every=every),
            Phase(HOLD_LIFTED, n_steps(cfg.hold_after_lift_s, dt), check_every=every, drop_test_every=every))


def push_phases(cfg, dt: float) -> tuple[Phase, ...]:
    """Each push and the rest after it; the object's position sampled every step, a drop test every
    :data:`CHECK_PERIOD_S` and after the last."""
    every = check_interval(dt)
    out = []
    for j in range(cfg.n_pushes):
        out.append(Phase(PUSH, n_steps(cfg.push_s, dt), check_every=every, check_last=False, drop_test_every=every,
                         drop_test_at_end=True, sample=True, push=j))
        out.append(Phase(REST, n_steps(cfg.rest_between_pushes_s, dt), check_every=every, check_last=False,
                         drop_test_every=every, drop_test_at_end=True, sample=True))
    return tuple(out)


def is_check_step(step: int, phase: Phase, k: int) -> bool:
    """Whether the honesty checks run after the episode's ``step``-th step (step ``k`` of ``phase``)."""
    return step % phase.check_every == 0 or (phase.check_last and k == phase.steps - 1)


def is_drop_test_step(phase: Phase, k: int) -> bool:
    """Whether the drop test runs after step ``k`` of ``phase`` (early exit only)."""
    return bool(phase.drop_test_every) and k % phase.drop_test_every == 0


def drop_failure(phase: Phase, rise: float) -> str:
    """The failure of an object that left the hand during ``phase``: ``dropped_during_push`` in the
    pushes (and the rests between them), :func:`lift_failure` of how far it had risen in the lift and
    the hold after it, and ``not_lifted`` before the lift."""
    if phase.sample:
        return "dropped_during_push"
    return lift_failure(rise) if phase.name in (LIFT, HOLD_LIFTED) else "not_lifted"


def speed_failure(hand_contacts: int) -> str:
    """An object faster than ``max_speed``: an instability while the hand touches it, else it has left
    the hand (:data:`LEFT_HAND`, which the stepper turns into :func:`drop_failure`)."""
    return "unstable_simulation" if hand_contacts > 0 else LEFT_HAND


# --------------------------------------------------------------------------- outcome rules

def lift_failure(rise: float) -> str:
    """A grasp that lost the object before the pushes: it was never lifted, or it was dropped."""
    return "dropped_during_lift" if rise > NEVER_LIFTED_RISE_M else "not_lifted"


def held_after_lift(rise: float, dropped: bool, cfg) -> bool:
    """Held at the end of the lift: risen at least ``lifted_min_rise`` and not dropped."""
    return not (rise < cfg.lifted_min_rise or dropped)


def push_outcome(x_cm2: float) -> str:
    """The outcome of a grasp that held through the pushes: success ("") or ``unstable_push``."""
    return "" if x_cm2 < SUCCESS_VARIANCE_CM2 else "unstable_push"


def position_variance_cm2(samples_m: np.ndarray) -> float:
    """``x``: the trace of the covariance of the sampled positions (n x 3, m) in cm^2."""
    P = np.asarray(samples_m) * 100.0  # cm
    return float(np.trace(np.cov(P.T)))


def quality_from_variance(x_cm2: float) -> float:
    """The paper's Q = 2 (exp(-x) - 0.5); x = inf gives -1."""
    if not np.isfinite(x_cm2):
        return -1.0
    if x_cm2 < 0:
        raise ValueError(f"a variance cannot be negative: {x_cm2}")
    return float(2.0 * (np.exp(-x_cm2) - 0.5))


def episode_quality(failure: str, x_cm2: float) -> float:
    """Q of an episode: from ``x`` where the grasp held through the pushes, else -1."""
    return quality_from_variance(x_cm2) if failure in ("", "unstable_push") else -1.0
