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
:data:`CHECK_EVERY` steps, and on a phase's last step where :attr:`Phase.check_last` says so.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

CHECK_EVERY = 5  # steps between honesty checks (warnings are counted, so none is missed)
LIFT_DROP_TEST_EVERY = 25  # steps between drop tests during the lift (early exit)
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


@dataclass(frozen=True)
class Phase:
    """One phase of the episode: ``steps`` simulation steps of the stepper's action for ``name``."""

    name: str
    steps: int
    check_last: bool = True  # the honesty checks run on the last step too (not only every CHECK_EVERY)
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


def approach_seconds(cfg, arm_cfg, segment_duration) -> float:
    """The approach's duration: the configured one, or longer where the arm's limits need it."""
    return max(cfg.approach_s, segment_duration(cfg.pregrasp_height, arm_cfg))


def lift_seconds(cfg, arm_cfg, segment_duration) -> float:
    """The lift's duration: the configured one, or longer where the arm's limits need it."""
    return max(cfg.lift_s, segment_duration(cfg.lift_height, arm_cfg))


def grasp_phases(cfg, dt: float, approach_s: float) -> tuple[Phase, ...]:
    """Approach, settle, close the fingers, close the thumb, hold."""
    return tuple(Phase(name, n_steps(s, dt), guarded_press=True) for name, s in (
        (APPROACH, approach_s), (SETTLE, cfg.settle_after_approach_s), (CLOSE_FINGERS, cfg.close_fingers_s),
        (CLOSE_THUMB, cfg.close_thumb_s), (HOLD, cfg.hold_s)))


def lift_phases(cfg, dt: float, lift_s: float) -> tuple[Phase, ...]:
    """Lift (drop test every :data:`LIFT_DROP_TEST_EVERY` steps, no last-step check), hold lifted."""
    return (Phase(LIFT, n_steps(lift_s, dt), check_last=False, drop_test_every=LIFT_DROP_TEST_EVERY),
            Phase(HOLD_LIFTED, n_steps(cfg.hold_after_lift_s, dt)))


def push_phases(cfg, dt: float) -> tuple[Phase, ...]:
    """Each push and the rest after it; the object's position sampled every step, a drop test after each."""
    out = []
    for j in range(cfg.n_pushes):
        out.append(Phase(PUSH, n_steps(cfg.push_s, dt), check_last=False, drop_test_at_end=True, sample=True, push=j))
        out.append(Phase(REST, n_steps(cfg.rest_between_pushes_s, dt), check_last=False, drop_test_at_end=True,
                         sample=True))
    return tuple(out)


def is_check_step(step: int, phase: Phase, k: int) -> bool:
    """Whether the honesty checks run after the episode's ``step``-th step (step ``k`` of ``phase``)."""
    return step % CHECK_EVERY == 0 or (phase.check_last and k == phase.steps - 1)


def is_drop_test_step(phase: Phase, k: int) -> bool:
    """Whether the lift's drop test runs after step ``k`` of ``phase``."""
    return bool(phase.drop_test_every) and k % phase.drop_test_every == 0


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
