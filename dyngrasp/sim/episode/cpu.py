"""One dynamic grasp episode: pre-shape, approach, close, lift 30 cm, push, measure.

Conventions (SI units; the paper's cm are converted here)
---------------------------------------------------------
* **Hand reference point**: the site ``grasp_center`` of the hand (:func:`dyngrasp.sim.hand.grasp_center_local`),
  fixed in the hand frame at (0.049, 0.019, -0.035) m from the palm centre: between the opposed
  thumb (which stands about 4.4 cm behind it, toward the wrist, at q = 0) and the index and
  middle pads as they close, 3.5 cm below the palm surface (the depth chosen on training
  shapes; see ``assets/hand/README.md``, "Pre-shape and grasp reference point").
* **Arm**: the wrist moves along straight minimum-jerk segments within the Kinova Gen3's
  speed and acceleration limits (:mod:`dyngrasp.sim.arm`). The approach is a guarded move: when
  the wrist force exceeds the arm's ``guard_force`` the descent stops and the arm then only
  presses with that force while the hand closes, so fingertips and nails can slide along the
  table; the lift starts from where the hand is.
* **Action** ``u = (x, y, z, psi, theta, phi, q)``: the reference point is placed at
  ``centroid + (x, y, z)`` (world axes, m; ``centroid`` is the *perceived* centroid), and the
  hand orientation is ``R = Rz(phi - pi/2) @ Ry(theta) @ Rx(psi)`` (hand frame: x along the
  fingers, y along the knuckle line toward the thumb, z out of the back of the hand; R = I is a
  palm-down hand with its fingers along world +x). So ``phi`` is the yaw of the knuckle line:
  at ``phi = 0`` the palm faces down, the thumb points to world +x and the fingers to world -y.
  ``theta`` is the pitch about the knuckle line (positive tips the fingertips down toward the
  table), ``psi`` the roll about the finger direction. ``q`` is the gesture's generalised DoF.
* **Quality**: during the pushes the object's position in the wrist frame is recorded every
  step; ``x`` is the trace of its covariance in cm^2 (the sum of the variances along the three
  axes), ``Q = 2 (exp(-x) - 0.5)`` in [-1, 1]. A grasp that never lifts the object or drops it
  gets ``x = inf``, ``Q = -1``. **Success**: lifted and ``x < 1 cm^2`` (the object's position
  varies by less than 1 cm RMS), i.e. ``Q > 2 (exp(-1) - 0.5) = -0.264``.
"""
from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field

import mujoco
import numpy as np

from dyngrasp.sim import arm as arm_mod
from dyngrasp.sim import gestures, hand
from dyngrasp.sim.scene import Scene, set_wrist_pose
from dyngrasp.sim.actions import check_action
from dyngrasp.sim.actions import wrist_pose

SUCCESS_VARIANCE_CM2 = 1.0
Q_SUCCESS_THRESHOLD = 2.0 * (np.exp(-SUCCESS_VARIANCE_CM2) - 0.5)

ARM_Z = arm_mod.ARM_JOINTS.index("arm_z")
CHECK_EVERY = 5  # steps between honesty checks (warnings are counted, so none is missed)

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


@dataclass(frozen=True)
class EpisodeConfig:
    """Timing and thresholds of an episode (seconds, metres, newtons).

    The defaults are the fast settings used for the datasets; :data:`REFERENCE_CONFIG` holds
    the slow, paper-like ones (longer phases, more pushes) that the benchmark compares
    labels against.
    """

    timestep: float = 0.002
    pregrasp_height: float = 0.10  # start of the approach above the grasp pose
    # approach_s and lift_s are the shortest durations; the arm's speed and acceleration
    # limits (dyngrasp.sim.arm.ArmConfig) may make a segment longer
    approach_s: float = 0.25
    settle_after_approach_s: float = 0.05
    close_fingers_s: float = 0.25
    close_thumb_s: float = 0.25
    hold_s: float = 0.1
    lift_height: float = 0.30
    lift_s: float = 0.6
    hold_after_lift_s: float = 0.2
    n_pushes: int = 6
    push_s: float = 0.15
    rest_between_pushes_s: float = 0.05
    push_force_max: float = 5.0
    lifted_min_rise: float = 0.2  # the object rose at least this much with the hand
    drop_distance: float = 0.05  # object further than this from its grasp pose in the wrist frame
    penetration_tol: float = 0.004  # deepest allowed hand-object penetration
    max_speed: float = 20.0  # object speed above which the simulation is deemed exploded
    guarded: bool = True  # the approach stops when the wrist force exceeds the arm's guard_force
    early_exit: bool = True  # stop as soon as the outcome is certain

    def __post_init__(self):
        if not (0 < self.timestep <= 0.01):
            raise ValueError(f"episode timestep {self.timestep} s outside (0, 0.01] s")
        for k in ("approach_s", "close_fingers_s", "close_thumb_s", "lift_s", "push_s"):
            if getattr(self, k) <= 0:
                raise ValueError(f"episode {k} must be positive")
        if self.n_pushes < 1:
            raise ValueError("episode n_pushes must be >= 1")
        if self.push_force_max < 0:
            raise ValueError("episode push_force_max must be >= 0")

    @classmethod
    def from_params(cls, params: dict) -> "EpisodeConfig":
        """The episode of params ``episode`` (the other fields keep the dataset defaults)."""
        ep = params["episode"]
        return cls(timestep=float(ep["timestep_s"]), lift_height=float(ep["lift_height_m"]),
                   n_pushes=int(ep["n_pushes"]), push_force_max=float(ep["push_force_max_n"]),
                   penetration_tol=float(ep["penetration_tol_m"]))


@dataclass
class Randomization:
    """Sim-to-real randomisation of one episode (scales are multiplicative)."""

    friction_scale: float = 1.0
    mass_scale: float = 1.0
    actuator_scale: float = 1.0

    @staticmethod
    def draw(rng: np.random.Generator, ranges: dict | None) -> "Randomization":
        if not ranges:
            return Randomization()
        return Randomization(**{k: float(rng.uniform(*ranges[k])) for k in
                                ("friction_scale", "mass_scale", "actuator_scale")})


@dataclass
class EpisodeResult:
    Q: float
    success: bool
    x_cm2: float  # trace of the covariance of the object position in the wrist frame [cm^2]
    lifted: bool
    lift_rise_m: float  # how far the object rose with the hand
    failure: str  # "" on success, else one of FAILURE_REASONS
    sim_time_s: float
    wall_time_s: float
    n_steps: int
    max_penetration_m: float
    detail: str = ""  # what exactly went wrong (e.g. which MuJoCo warning)
    push_forces: list = field(default_factory=list)  # (n, 3) N, as applied

    def as_row(self) -> dict:
        d = asdict(self)
        d["push_forces"] = np.asarray(self.push_forces, float).ravel().tolist()
        return d


REFERENCE_CONFIG = EpisodeConfig(approach_s=0.4, settle_after_approach_s=0.1, close_fingers_s=0.3,
                                 close_thumb_s=0.3, hold_s=0.2, lift_s=1.0, hold_after_lift_s=0.3,
                                 n_pushes=10, push_s=0.2, rest_between_pushes_s=0.1,
                                 early_exit=False)


def quality_from_variance(x_cm2: float) -> float:
    """The paper's Q = 2 (exp(-x) - 0.5); x = inf gives -1."""
    if not np.isfinite(x_cm2):
        return -1.0
    if x_cm2 < 0:
        raise ValueError(f"a variance cannot be negative: {x_cm2}")
    return float(2.0 * (np.exp(-x_cm2) - 0.5))


class _Monitor:
    """Honesty checks: NaN, MuJoCo warnings, explosions, hand-object penetration (vectorised)."""

    def __init__(self, model, cfg):
        self.model, self.cfg = model, cfg
        self.obj_body = model.body("object").id
        hand_body = np.array([is_hand_body(model, b) for b in range(model.nbody)])
        self.hand_geom = hand_body[model.geom_bodyid]
        self.obj_geom = model.geom_bodyid == self.obj_body
        self.obj_dof = model.jnt_dofadr[model.joint("object").id]
        self.max_pen = 0.0
        self.reason_detail = ""

    def _pairs(self, data):
        n = data.ncon
        if n == 0:
            return np.zeros(0, bool), np.zeros(0)
        g1 = data.contact.geom1[:n]
        g2 = data.contact.geom2[:n]
        ho = (self.hand_geom[g1] & self.obj_geom[g2]) | (self.hand_geom[g2] & self.obj_geom[g1])
        return ho, data.contact.dist[:n]

    def check(self, data) -> str:
        if not (np.isfinite(data.qpos).all() and np.isfinite(data.qvel).all()):
            self.reason_detail = "non-finite state"
            return "unstable_simulation"
        counts = data.warning.number
        if counts.any():
            self.reason_detail = f"MuJoCo warning {mujoco.mjtWarning(int(np.argmax(counts > 0))).name}"
            return "unstable_simulation"
        v = data.qvel[self.obj_dof:self.obj_dof + 3]
        if float(v @ v) > self.cfg.max_speed ** 2:
            self.reason_detail = f"object speed {np.sqrt(float(v @ v)):.1f} m/s"
            return "unstable_simulation"
        ho, dist = self._pairs(data)
        if ho.any():
            pen = float(-dist[ho].min())
            if pen > self.max_pen:
                self.max_pen = pen
        if self.max_pen > self.cfg.penetration_tol:
            self.reason_detail = f"hand-object penetration {1000 * self.max_pen:.1f} mm"
            return "penetration"
        return ""

    def hand_object_contacts(self, data) -> int:
        ho, _ = self._pairs(data)
        return int(ho.sum())


def is_hand_body(model, b) -> bool:
    root = model.body("hand").id
    while b > 0:
        if b == root:
            return True
        b = model.body_parentid[b]
    return False


def pregrasp_collides(scene: Scene, data: mujoco.MjData, pos, quat, gesture: str) -> bool:
    """True if the hand, pre-shaped for ``gesture`` at the pose (pos, quat), touches table or object."""
    m = scene.model
    set_wrist_pose(m, data, pos, quat, teleport=True)
    preshape(m, data, gesture)
    mujoco.mj_forward(m, data)
    for c in data.contact[:data.ncon]:
        b1, b2 = m.geom_bodyid[c.geom1], m.geom_bodyid[c.geom2]
        if is_hand_body(m, b1) or is_hand_body(m, b2):
            if c.dist < 0:
                return True
    return False


def preshape(model, data, gesture):
    """Fingers open (q = 0), thumb ab/adduction at the gesture's value: set joints directly."""
    ctrl = hand.gesture_controls(model, gesture, 0.0)
    hand.apply_controls(model, data, ctrl)
    params = hand.tendon_params(model)
    targets = gestures.joint_targets(gesture, 0.0)
    data.joint("thumb_aa").qpos[0] = targets["thumb_aa"]
    for d, joints in hand.FINGER_JOINTS.items():
        angle = targets["thumb_fe" if d == "thumb" else d]
        for j, a in zip(joints, params[d].free_air_joint_angles(angle)):
            data.joint(j).qpos[0] = a
    for joints in hand.FINGER_JOINTS.values():
        for j in joints:
            data.joint(j).qvel[0] = 0.0


def run_episode(scene: Scene, initial_state: np.ndarray, centroid, gesture: str, action,
                rng: np.random.Generator, cfg: EpisodeConfig = EpisodeConfig(),
                randomization: Randomization | None = None, recorder=None) -> EpisodeResult:
    """Simulate one grasp of the object in ``scene``.

    ``initial_state`` is the full physics state (``mj_getState`` with ``mjSTATE_PHYSICS``)
    of the settled scene; the episode starts from it, so grasps of one placement are
    independent. ``rng`` draws the push forces. ``recorder(phase, model, data)``, if given, is
    called every step (for figures).
    """
    t_wall = time.perf_counter()
    gestures.check_gesture(gesture)
    a = check_action(action)
    m = scene.model
    if abs(m.opt.timestep - cfg.timestep) > 1e-12:
        m.opt.timestep = cfg.timestep
    dt = m.opt.timestep
    rnd = randomization or Randomization()
    saved = _apply_randomization(m, rnd)
    try:
        return _run(scene, m, initial_state, centroid, gesture, a, rng, cfg, dt, recorder, t_wall)
    finally:
        _restore(m, saved)


def randomized_fields(m, rnd: Randomization) -> dict[str, np.ndarray]:
    """The model fields an episode's randomisation changes, with their randomised values: every
    geom's sliding friction, the object's mass and inertia, the six hand actuators' force limits
    (the arm's limits are the arm's)."""
    friction = m.geom_friction.copy()
    friction[:, 0] *= rnd.friction_scale
    ob = m.body("object").id
    mass, inertia = m.body_mass.copy(), m.body_inertia.copy()
    mass[ob] *= rnd.mass_scale
    inertia[ob] *= rnd.mass_scale
    forcerange = m.actuator_forcerange.copy()
    for name in hand.ACTUATORS:
        forcerange[m.actuator(name).id] *= rnd.actuator_scale
    return {"geom_friction": friction, "body_mass": mass, "body_inertia": inertia,
            "actuator_forcerange": forcerange}


def _apply_randomization(m, rnd: Randomization):
    fields = randomized_fields(m, rnd)
    saved = {k: getattr(m, k).copy() for k in fields}
    for k, v in fields.items():
        getattr(m, k)[:] = v
    return saved


def _restore(m, saved):
    for k, v in saved.items():
        getattr(m, k)[:] = v


def draw_push_forces(rng: np.random.Generator, cfg: EpisodeConfig) -> np.ndarray:
    """The episode's ``n_pushes`` push forces (N, n x 3): directions uniform on the sphere,
    magnitudes uniform in [0, push_force_max]; the first draws of an episode's ``rng``."""
    forces = rng.normal(size=(cfg.n_pushes, 3))
    forces /= np.linalg.norm(forces, axis=1, keepdims=True)
    forces *= rng.uniform(0.0, cfg.push_force_max, size=(cfg.n_pushes, 1))
    return forces


def _run(scene, m, initial_state, centroid, gesture, a, rng, cfg, dt, recorder, t_wall):
    d = mujoco.MjData(m)
    mujoco.mj_setState(m, d, initial_state, mujoco.mjtState.mjSTATE_PHYSICS)
    mujoco.mj_forward(m, d)
    forces = draw_push_forces(rng, cfg)
    pos, quat = wrist_pose(centroid, a)
    steps = 0
    mon = _Monitor(m, cfg)
    obj_z0 = float(d.body("object").xipos[2])

    def result(failure, lifted=False, rise=0.0, x=np.inf):
        Q = quality_from_variance(x) if not failure else -1.0
        if failure == "unstable_push":
            Q = quality_from_variance(x)
        return EpisodeResult(Q=Q, success=(not failure), x_cm2=float(x), lifted=lifted,
                             lift_rise_m=float(rise), failure=failure, sim_time_s=steps * dt,
                             wall_time_s=time.perf_counter() - t_wall, n_steps=steps,
                             max_penetration_m=mon.max_pen, detail=mon.reason_detail if failure else "",
                             push_forces=forces.tolist())

    pre = pos + np.array([0.0, 0.0, cfg.pregrasp_height])
    if pregrasp_collides(scene, d, pre, quat, gesture):
        return result("infeasible_pregrasp")
    # restore the object state (pregrasp_collides only moved the hand)
    mujoco.mj_setState(m, d, initial_state, mujoco.mjtState.mjSTATE_PHYSICS)
    set_wrist_pose(m, d, pre, quat, teleport=True)
    preshape(m, d, gesture)
    mujoco.mj_forward(m, d)
    open_ctrl = hand.gesture_controls(m, gesture, 0.0)
    close_ctrl = hand.gesture_controls(m, gesture, float(a[6]))
    fingers = ("index", "middle", "ring", "little")

    def step(phase, n, each=None):
        nonlocal steps
        for k in range(n):
            if each is not None:
                each(k / max(n - 1, 1))
            if guard["stopped"]:
                press()
            mujoco.mj_step(m, d)
            steps += 1
            if recorder is not None:
                recorder(phase, m, d)
            if steps % CHECK_EVERY == 0 or k == n - 1:
                bad = mon.check(d)
                if bad:
                    return bad
        return ""

    arm = arm_mod.Arm(m)
    arm_cfg = scene.config.arm
    hand_id, obj_id = m.body("hand").id, m.body("object").id
    q_pre, q_grasp = arm_mod.joint_values(pre, quat), arm_mod.joint_values(pos, quat)

    def rel_pos():
        R = d.xmat[hand_id].reshape(3, 3)
        return R.T @ (d.xipos[obj_id] - d.xpos[hand_id])

    def segment(q0, q1, seconds):
        """Servo targets along the straight segment q0 -> q1 (minimum jerk, ``seconds`` long)."""
        dq = q1 - q0

        def each(s):
            p, dp = arm_mod.min_jerk(s)
            arm.command(d, q0 + p * dq, dp / seconds * dq)
        return each

    guard = {"stopped": False, "q": None}
    z_slide = ARM_Z

    def press():
        """After the guard has tripped: fingers and nails may press on the table, the arm only
        with the guard force."""
        arm.press(d, guard["q"], arm_cfg.guard_force)

    def approach_guarded(s):
        if guard["stopped"]:
            return
        if cfg.guarded and s > 0 and np.linalg.norm(arm.wrist_force(d)) > arm_cfg.guard_force:
            guard["stopped"] = True  # a guarded move: stop where the hand is, then press lightly
            guard["q"] = arm.q(d)
            press()
            return
        approach(s)

    approach_s = max(cfg.approach_s, arm_mod.segment_duration(cfg.pregrasp_height, arm_cfg))
    approach = segment(q_pre, q_grasp, approach_s)

    n = lambda seconds: max(1, int(round(seconds / dt)))  # noqa: E731
    for phase, seconds, fn in (
        ("approach", approach_s, approach_guarded),
        ("settle", cfg.settle_after_approach_s, None),
        ("close_fingers", cfg.close_fingers_s,
         lambda s: hand.apply_controls(m, d, {f: open_ctrl[f] + arm_mod.min_jerk(s)[0] * (close_ctrl[f] - open_ctrl[f]) for f in fingers})),
        ("close_thumb", cfg.close_thumb_s,
         lambda s: hand.apply_controls(m, d, {"thumb_fe": open_ctrl["thumb_fe"] + arm_mod.min_jerk(s)[0] * (close_ctrl["thumb_fe"] - open_ctrl["thumb_fe"])})),
        ("hold", cfg.hold_s, None),
    ):
        bad = step(phase, n(seconds), fn)
        if bad:
            return result(bad)
    # object pose relative to the wrist at the end of the grasp
    rel0 = rel_pos()
    if cfg.early_exit and mon.hand_object_contacts(d) == 0:
        return result("not_lifted")

    # lift straight up from where the arm is holding the hand now
    guard["stopped"] = False
    q_low = d.ctrl[arm.act].copy()
    if guard["q"] is not None:  # after a guarded stop, from where the hand is
        q_low = guard["q"].copy()
        q_low[z_slide] = d.qpos[arm.qadr[z_slide]]
    q_top = q_low + np.array([0.0, 0.0, cfg.lift_height, 0.0, 0.0, 0.0])
    lift_s = max(cfg.lift_s, arm_mod.segment_duration(cfg.lift_height, arm_cfg))
    lift = segment(q_low, q_top, lift_s)

    def dropped():
        return np.linalg.norm(rel_pos() - rel0) > cfg.drop_distance

    nl = n(lift_s)
    for k in range(nl):
        lift(k / max(nl - 1, 1))
        mujoco.mj_step(m, d)
        steps += 1
        if recorder is not None:
            recorder("lift", m, d)
        if steps % CHECK_EVERY == 0:
            bad = mon.check(d)
            if bad:
                return result(bad)
        if cfg.early_exit and k % 25 == 0 and dropped():
            rise = float(d.body("object").xipos[2]) - obj_z0
            return result("dropped_during_lift" if rise > 0.02 else "not_lifted", rise=rise)
    bad = step("hold_lifted", n(cfg.hold_after_lift_s))
    if bad:
        return result(bad)
    rise = float(d.body("object").xipos[2]) - obj_z0
    if rise < cfg.lifted_min_rise or dropped():
        return result("not_lifted" if rise < 0.02 else "dropped_during_lift", rise=rise)

    # pushes: random forces at the object's centre of mass, position recorded in the wrist frame
    ob = obj_id
    samples = []
    for f in forces:
        for phase, seconds, force in (("push", cfg.push_s, f), ("rest", cfg.rest_between_pushes_s, None)):
            d.xfrc_applied[ob, :3] = 0.0 if force is None else force
            for _ in range(n(seconds)):
                mujoco.mj_step(m, d)
                steps += 1
                if recorder is not None:
                    recorder(phase, m, d)
                bad = mon.check(d) if steps % CHECK_EVERY == 0 else ""
                if bad:
                    d.xfrc_applied[ob, :3] = 0.0
                    return result(bad, lifted=True, rise=rise)
                samples.append(rel_pos())
            if cfg.early_exit and dropped():
                d.xfrc_applied[ob, :3] = 0.0
                return result("dropped_during_push", lifted=True, rise=rise)
    d.xfrc_applied[ob, :3] = 0.0
    if dropped():
        return result("dropped_during_push", lifted=True, rise=rise)
    P = np.asarray(samples) * 100.0  # cm
    x = float(np.trace(np.cov(P.T)))
    failure = "" if x < SUCCESS_VARIANCE_CM2 else "unstable_push"
    r = result(failure, lifted=True, rise=rise, x=x)
    r.Q = quality_from_variance(x)
    return r
