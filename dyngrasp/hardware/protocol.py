"""The paper's real-robot protocol (section 4.2), step by step, on any backend.

(park) -> capture -> plan -> pre-shape -> pre-grasp -> approach -> close -> lift -> hold ->
report -> open -> retreat. Every step is written to the run's log (:class:`RunLog`, one JSON line per
event: wall time, device time, the commanded and the measured pose, the hand's motors).

* **park** first: the arm's current pose is checked, then it moves (checked) to the park pose,
  out of the camera's view;
* **capture**: one depth frame, reprojected into the planner's virtual overhead camera
  (:mod:`.reprojection`) with the calibration;
* **plan**: the project's :class:`dyngrasp.plan.planner.Planner` (the gesture and action its configuration picks);
* the grasp pose is the episode's (:func:`dyngrasp.sim.episode.cpu.wrist_pose`); pre-grasp is 10 cm
  above it, the lift 30 cm; **every** pose of the run is checked by the
  :class:`.safety.SafetyGuard` and the arm's own inverse kinematics before the first motion
  toward the object (a plan with one refused pose moves nothing further); transit moves stop
  on unexpected contact (the guard's ``max_force``);
* **approach** is a guarded move: the arm stops when the wrist force exceeds the guard force
  (the real Kinova: its tool wrench estimate), as in the simulated episodes;
* **close**: the fingers, then the thumb (the episode's order);
* **report**: held or not; the twin knows (the object rose with the hand and stayed);
  a real run asks the operator, or a ``judge`` the lab provides;
* **open**: the object is first lowered back to where it was grasped, then released;
  **retreat**: up to the pre-grasp height, then to the park pose.

A dry run (``SafetyGuard(dry_run=True)``) does the capture, the plan and the checks and logs
the poses it would send, without moving anything. Any exception or interrupt during the
motion stops the arm and the hand (:func:`.safety.stop_on_error`).
"""
from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from dyngrasp.infra import metrics
from dyngrasp.infra.rng import stream
from dyngrasp.sim.episode.cpu import EpisodeConfig
from dyngrasp.sim.scene import HAND_PARK_POS
from . import transforms as tf
from .calibration import Calibration
from .interfaces import Arm, DepthCamera, Hand
from .reprojection import ReprojectionConfig, overhead_depth
from .safety import SafetyError, SafetyGuard, stop_on_error
from dyngrasp.sim import actions

STEPS = ("capture", "plan", "preshape", "pregrasp", "approach", "close", "lift", "hold", "report", "open",
         "retreat")


@dataclass(frozen=True)
class ProtocolConfig:
    pregrasp_height: float = EpisodeConfig().pregrasp_height  # m above the grasp pose (the planner's and the episode's)
    lift_height: float = EpisodeConfig().lift_height  # m (paper: 30 cm)
    approach_speed: float = 0.05  # m/s, the guarded approach
    transit_speed: float | None = None  # m/s; None: the safety cap
    close_fingers_s: float = EpisodeConfig().close_fingers_s  # s, the episode's closing ramps (assets/hand/README.md)
    close_thumb_s: float = EpisodeConfig().close_thumb_s
    settle_s: float = 0.05
    hold_s: float = 2.0  # held this long at the top before the report
    open_s: float = 0.5
    place_clearance: float = 0.01  # m above the grasp height when the object is put back
    park_position: tuple = tuple(float(v) for v in HAND_PARK_POS)  # m, table frame: the scene's park, out of the camera's view

    def __post_init__(self):
        for k in ("pregrasp_height", "lift_height", "approach_speed", "close_fingers_s", "close_thumb_s",
                  "hold_s", "open_s"):
            if not getattr(self, k) > 0:
                raise ValueError(f"protocol {k} must be positive")


class RunLog:
    """The run folder: ``log.jsonl`` (one event a line) and whatever the run saves beside it.
    ``folder=None`` keeps the events in memory only (the robustness study's many trials)."""

    def __init__(self, folder: str | Path | None, clock=None):
        self.folder = Path(folder) if folder is not None else None
        self.path = None
        if self.folder is not None:
            self.folder.mkdir(parents=True, exist_ok=True)
            self.path = self.folder / "log.jsonl"
        self.clock = clock
        self.events: list[dict] = []
        self.t0 = time.monotonic()

    def __call__(self, step: str, **fields) -> dict:
        ev = {"step": step, "t_wall_s": round(time.monotonic() - self.t0, 4)}
        if self.clock is not None:
            ev["t_device_s"] = round(float(self.clock()), 4)
        ev.update(metrics.clean(fields, 6))
        self.events.append(ev)
        if self.path is not None:
            with self.path.open("a") as fh:
                fh.write(json.dumps(ev) + "\n")
        return ev

    def steps(self) -> list[str]:
        return [e["step"] for e in self.events]


@dataclass
class Devices:
    arm: Arm
    hand: Hand
    camera: DepthCamera
    sleep: callable = time.sleep  # the twin steps its simulation instead
    clock: callable = time.monotonic


@dataclass
class GraspReport:
    outcome: str  # "held", "dropped", "refused", "planning_failed", "dry_run", "stopped"
    gesture: str = ""
    action: list = field(default_factory=list)
    predicted_quality: float = float("nan")
    detail: str = ""
    poses: dict = field(default_factory=dict)  # name -> 4 x 4 list, base frame
    plan_time_s: float = float("nan")

    @property
    def held(self) -> bool:
        return self.outcome == "held"

    def as_row(self) -> dict:
        d = asdict(self)
        d.pop("poses")
        return d


def park_pose(cfg: ProtocolConfig, T_table_base: np.ndarray) -> np.ndarray:
    """The park pose in the base frame: palm down, fingers along table +x."""
    return tf.inv(T_table_base) @ tf.make(np.eye(3), cfg.park_position)


def grasp_poses(plan, cfg: ProtocolConfig, T_table_base: np.ndarray) -> dict[str, np.ndarray]:
    """The run's hand poses in the base frame: pregrasp, grasp, lift, place."""
    pos, quat = actions.wrist_pose(plan.centroid, plan.action)
    R = actions.hand_orientation(*plan.action[3:6])
    Tb = tf.inv(T_table_base)
    up = np.array([0.0, 0.0, 1.0])
    return {"pregrasp": Tb @ tf.make(R, pos + cfg.pregrasp_height * up),
            "grasp": Tb @ tf.make(R, pos),
            "lift": Tb @ tf.make(R, pos + cfg.lift_height * up),
            "place": Tb @ tf.make(R, pos + cfg.place_clearance * up)}


def capture_and_plan(devices: Devices, planner, calibration: Calibration, log: RunLog,
                     rng: np.random.Generator, reprojection: ReprojectionConfig = ReprojectionConfig()):
    """Capture a frame, reproject it for the planner and plan: (plan, overhead view, frame)."""
    frame = devices.camera.capture()
    view = overhead_depth(frame, calibration.T_table_camera, planner.camera, reprojection)
    log("capture", timestamp=frame.timestamp, valid_fraction=float((frame.depth > 0).mean()),
        table_tilt_deg=view.plane.tilt_deg, table_residual_mm=1000 * view.plane.residual_m,
        object_points=view.n_object_points)
    plan = planner.plan(view.depth, rng)
    log("plan", gesture=plan.gesture, action=plan.action, predicted_quality=plan.predicted_quality,
        centroid=plan.centroid, phi0=plan.phi0, feasible=plan.n_feasible, time_s=plan.timings["total"])
    return plan, view, frame


def _refused(log, report, exc) -> GraspReport:
    log("refused", error=str(exc))
    report.outcome, report.detail = "refused", str(exc)
    return report


def run_grasp(devices: Devices, planner, calibration: Calibration, guard: SafetyGuard, log: RunLog,
              rng: np.random.Generator, cfg: ProtocolConfig = ProtocolConfig(), judge=None,
              reprojection: ReprojectionConfig = ReprojectionConfig()) -> GraspReport:
    """One grasp, capture to retreat (module docstring). ``judge(devices) -> (held, detail)``
    decides the report; without it the outcome is asked of the operator.

    Before anything moves: the guard must agree with the calibration, the arm's current pose
    and the park pose must be allowed; then (not in a dry run) the arm goes to the park pose,
    out of the camera's view. Every pose of the plan is checked (box, floor, reach, the arm's
    own inverse kinematics) before the first motion toward the object. Transit moves stop on
    any wrist force above the guard's ``max_force`` (unexpected contact: the run stops); the
    approach and the put-down are guarded moves that stop at ``guard_force``.
    """
    from dyngrasp.plan.planner import PlanningError

    arm, hand = devices.arm, devices.hand
    guard.check_calibration(calibration.T_table_base)
    report = GraspReport("")
    park = park_pose(cfg, calibration.T_table_base)
    try:
        guard.check_pose(arm.state().pose, "start pose")
        guard.check_pose(park, "park")
        speed = guard.check_speed(cfg.transit_speed)
        slow = guard.check_speed(min(cfg.approach_speed, guard.config.speed_cap))
    except SafetyError as exc:
        return _refused(log, report, exc)
    moving = guard.may_move()  # SafetyError when unconfirmed; False in a dry run

    def move(step, T, v, stop_force=None):
        guarded = stop_force is not None
        r = arm.move_to(T, v, stop_force=stop_force if guarded else guard.config.max_force)
        st = arm.state()
        log(step, commanded=T, measured=r.pose, reached=r.reached, stopped_by_force=r.stopped_by_force,
            duration_s=r.duration_s, wrench=st.wrench)
        if st.fault:
            raise SafetyError(f"arm fault during {step}: {st.fault}")
        if r.stopped_by_force and not guarded:
            raise SafetyError(f"unexpected contact during {step}: wrist force above {guard.config.max_force} N")
        guard.check_force(st.wrench, step)
        return r

    if moving:
        with stop_on_error(arm, hand, log=log):
            move("park", park, speed)
    try:
        plan, _, _ = capture_and_plan(devices, planner, calibration, log, rng, reprojection)
    except PlanningError as exc:
        log("plan", error=str(exc))
        return GraspReport("planning_failed", detail=str(exc))
    report = GraspReport("", plan.gesture, np.asarray(plan.action).tolist(), float(plan.predicted_quality),
                         plan_time_s=float(plan.timings["total"]))
    poses = grasp_poses(plan, cfg, calibration.T_table_base)
    poses["park"] = park
    report.poses = {k: np.round(v, 6).tolist() for k, v in poses.items()}
    try:
        for name, T in poses.items():
            guard.check_pose(T, name)
            if not arm.reachable(T):
                raise SafetyError(f"{name}: the arm's inverse kinematics finds no solution (unreachable)")
    except SafetyError as exc:
        return _refused(log, report, exc)
    if not moving:  # a dry run: everything checked, nothing sent
        log("dry_run", poses=report.poses)
        report.outcome = "dry_run"
        return report

    with stop_on_error(arm, hand, log=log):
        hand.preshape(plan.gesture, cfg.open_s)
        log("preshape", gesture=plan.gesture, hand=hand.read().positions)
        move("pregrasp", poses["pregrasp"], speed)
        move("approach", poses["grasp"], slow, stop_force=guard.config.guard_force)
        devices.sleep(cfg.settle_s)
        hand.close_to(plan.gesture, float(plan.action[6]), cfg.close_fingers_s, cfg.close_thumb_s)
        rd = hand.read()
        log("close", q=float(plan.action[6]), positions=rd.positions, efforts=rd.efforts, unit=rd.effort_unit)
        move("lift", poses["lift"], speed)
        devices.sleep(cfg.hold_s)
        rd = hand.read()
        log("hold", seconds=cfg.hold_s, positions=rd.positions, efforts=rd.efforts, unit=rd.effort_unit)
        if judge is None:
            reply = input("Is the object held in the hand? [y/n] ")
            held, detail = reply.strip().lower().startswith("y"), "operator"
        else:
            held, detail = judge(devices)
        report.outcome, report.detail = ("held" if held else "dropped"), detail
        log("report", outcome=report.outcome, detail=detail)
        move("open", poses["pregrasp"], speed)
        move("open", poses["place"], slow, stop_force=guard.config.guard_force)
        hand.open(plan.gesture, cfg.open_s)
        log("open", hand=hand.read().positions)
        move("retreat", poses["pregrasp"], speed)
        move("retreat", poses["park"], speed)
    return report


def run_session(devices: Devices, planner, calibration: Calibration, guard: SafetyGuard, run_dir: str | Path,
                objects, seed: int, cfg: ProtocolConfig = ProtocolConfig(), ask=input) -> list[dict]:
    """The paper's real-robot run: for each object, the operator places it and judges the grasp.
    One log folder per object under ``run_dir``; the devices are closed at the end, whatever happens."""
    rows = []
    try:
        for k, name in enumerate(objects):
            ask(f"Place {name} on the table, in the camera's view, then press Enter")
            rep = run_grasp(devices, planner, calibration, guard, RunLog(Path(run_dir) / f"{k:02d}_{name}",
                            clock=devices.clock), stream(seed, k), cfg)
            rows.append({"object": name, **rep.as_row()})
    finally:
        for dev in (devices.arm, devices.hand, devices.camera):
            dev.close()
    return rows
