"""Safety before motion: the workspace box, the table floor, the speed cap, dry runs, the
operator's confirmation, and stopping everything on an error or an interrupt.

Every pose the protocol sends is first checked here, in the *table* frame (the frame the box
and the floor are defined in) and in the arm's base frame (reach):

* the hand frame's origin (palm centre) must lie inside ``workspace`` (an axis-aligned box,
  table frame) and at least ``floor_clearance`` above the table top;
* the wrist must be within the arm's reach (distance from the base in [min_reach, reach]);
* speeds are capped at ``speed_cap`` (default 0.15 m/s, well below the Gen3's 0.5 m/s);
* nothing moves before :meth:`SafetyGuard.confirm` has been answered "yes" for this run,
  and nothing at all moves in a dry run (poses are checked and logged, not sent).

A refused pose raises :class:`SafetyError` before any device is commanded.
:func:`stop_on_error` wraps a motion: on any exception, Ctrl-C or a notebook interrupt
(both are ``KeyboardInterrupt``) it stops the arm and the hand, then re-raises.
"""
from __future__ import annotations

import contextlib
from dataclasses import dataclass

import numpy as np

from dyngrasp.sim.arm import DEFAULT_ARM
from dyngrasp.plan.planner import ArmReach
from . import transforms as tf


class SafetyError(RuntimeError):
    """A motion was refused before anything moved."""


@dataclass(frozen=True)
class SafetyConfig:
    workspace_min: tuple = (-0.40, -0.40, 0.0)  # m, table frame (the table top): the palm centre stays inside
    workspace_max: tuple = (0.40, 0.40, 0.60)
    floor_clearance: float = 0.01  # m: the palm centre at least this far above the table top
    speed_cap: float = 0.15  # m/s, every Cartesian move
    arm_max_speed: float = DEFAULT_ARM.max_speed  # m/s, Kinova Gen3 maximum Cartesian speed (a cap above it is refused)
    reach: float = ArmReach().reach  # m from the base (Gen3: 902 mm), the planner's reach
    min_reach: float = ArmReach().min_reach
    guard_force: float = DEFAULT_ARM.guard_force  # N, the guarded approach stops above it (the episode's)
    max_force: float = 30.0  # N: any measured wrist force above it stops the run

    def __post_init__(self):
        lo, hi = np.asarray(self.workspace_min, float), np.asarray(self.workspace_max, float)
        if lo.shape != (3,) or hi.shape != (3,) or not np.all(lo < hi):
            raise ValueError(f"safety workspace must be two 3-vectors with min < max, got {lo}, {hi}")
        if not (0 < self.speed_cap <= self.arm_max_speed):
            raise ValueError(f"safety speed_cap must be in (0, {self.arm_max_speed}] m/s (the arm's "
                             f"maximum), got {self.speed_cap}")
        if self.floor_clearance < 0:
            raise ValueError("safety floor_clearance must be >= 0")
        if not (0 < self.min_reach < self.reach):
            raise ValueError("safety needs 0 < min_reach < reach")
        if not (0 < self.guard_force < self.max_force):
            raise ValueError("safety needs 0 < guard_force < max_force")


class SafetyGuard:
    """Checks poses and speeds against a :class:`SafetyConfig`; holds the run's confirmation."""

    def __init__(self, config: SafetyConfig, T_table_base: np.ndarray, dry_run: bool = False):
        self.config = config
        self.T_table_base = tf.check(T_table_base, "T_table_base")
        self.dry_run = bool(dry_run)
        self.confirmed = False

    def confirm(self, answer: str | None = None, ask=input) -> bool:
        """The operator's explicit go-ahead before the first motion of a run.

        ``answer`` given (e.g. a notebook parameter) is used as the reply; otherwise ``ask``
        prompts. Only "yes" confirms; anything else leaves the run unconfirmed.
        """
        reply = answer if answer is not None else ask(
            "The arm is about to move. Workspace clear, emergency stop in reach? Type 'yes' to go: ")
        self.confirmed = str(reply).strip().lower() == "yes"
        return self.confirmed

    def check_pose(self, T_base_hand: np.ndarray, what: str = "pose") -> np.ndarray:
        """The pose in the table frame if it is allowed, else :class:`SafetyError` (nothing moves)."""
        cfg = self.config
        T = np.asarray(T_base_hand, float)
        if T.shape != (4, 4) or not np.all(np.isfinite(T)):
            raise SafetyError(f"{what}: not a finite 4 x 4 pose")
        p_table = (self.T_table_base @ T)[:3, 3]
        lo, hi = np.asarray(cfg.workspace_min), np.asarray(cfg.workspace_max)
        if np.any(p_table < lo) or np.any(p_table > hi):
            raise SafetyError(f"{what}: palm centre {np.round(p_table, 3).tolist()} m (table frame) is outside "
                              f"the workspace box {list(cfg.workspace_min)} .. {list(cfg.workspace_max)}")
        if p_table[2] < cfg.floor_clearance:
            raise SafetyError(f"{what}: palm centre {1000 * p_table[2]:.0f} mm above the table, below the "
                              f"floor of {1000 * cfg.floor_clearance:.0f} mm")
        d = float(np.linalg.norm(T[:3, 3]))
        if not (cfg.min_reach <= d <= cfg.reach):
            raise SafetyError(f"{what}: {d:.3f} m from the arm's base, outside its reach "
                              f"[{cfg.min_reach}, {cfg.reach}] m (unreachable)")
        return p_table

    def check_speed(self, speed: float | None) -> float:
        """The speed to use: ``speed`` if allowed (None: the cap); above the cap is refused."""
        cfg = self.config
        if speed is None:
            return cfg.speed_cap
        if not (np.isfinite(speed) and speed > 0):
            raise SafetyError(f"speed must be positive, got {speed}")
        if speed > cfg.speed_cap + 1e-12:
            raise SafetyError(f"speed {speed} m/s is above the cap of {cfg.speed_cap} m/s")
        return float(speed)

    def check_calibration(self, T_table_base: np.ndarray) -> None:
        """The guard's arm base must be the calibration's (the box is checked in the table frame)."""
        if not np.allclose(np.asarray(T_table_base, float), self.T_table_base, atol=1e-9):
            raise SafetyError("the safety guard and the calibration disagree on where the arm's base is: "
                              "make the guard with the calibration's T_table_base")

    def check_force(self, wrench: np.ndarray, what: str = "wrist") -> None:
        f = float(np.linalg.norm(np.asarray(wrench, float)[:3]))
        if f > self.config.max_force:
            raise SafetyError(f"{what} force {f:.1f} N above the limit of {self.config.max_force} N")

    def may_move(self) -> bool:
        """True when motions are sent to the devices; SafetyError when the run is unconfirmed."""
        if self.dry_run:
            return False
        if not self.confirmed:
            raise SafetyError("no explicit confirmation for this run: call confirm() and answer 'yes' "
                              "(or run with dry_run=True to plan without moving)")
        return True


@contextlib.contextmanager
def stop_on_error(*devices, log=None):
    """Run a motion; on any exception or interrupt, ``stop()`` every device and re-raise."""
    try:
        yield
    except BaseException as exc:  # KeyboardInterrupt too: the notebook's interrupt stops the arm
        for dev in devices:
            try:
                dev.stop()
            except Exception as stop_exc:  # keep stopping the others
                if log is not None:
                    log("stop_failed", device=type(dev).__name__, error=repr(stop_exc))
        if log is not None:
            log("stopped", reason=type(exc).__name__, error=str(exc))
        raise
