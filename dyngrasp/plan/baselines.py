"""Static-analysis baseline (paper section 4.3): a GraspIt!-style quasi-static grasp planner.

What it is
----------
GraspIt!'s classic planner (Miller & Allen 2004; Ciocarlie & Allen 2009 "eigengrasps") searches
the hand's wrist pose and a low-dimensional posture subspace with simulated annealing; every
candidate is closed with *autograsp* (each finger link flexes along its coupled free path and
stops where it touches something) and scored by the Ferrari-Canny epsilon quality ``Q1`` of the
resulting contacts. Here the same hand and gestures as the dynamic pipeline are used: a
gesture's single DoF ``q`` plays the role of the eigengrasp amplitude, and since autograsp
closes it until contact, the search is over the gesture (a discrete choice) and the 6-D wrist
pose ``(x, y, z, psi, theta, phi)`` of :func:`dyngrasp.sim.episode.cpu.wrist_pose`.

* :func:`close_kinematically` -- autograsp: no dynamics at all; the hand is teleported to the
  pose, pre-shaped (``q = 0``), and ``q`` advances from 0 to 1 in ``n_steps``; every digit
  follows its free-air joint path (:meth:`dyngrasp.sim.hand.TendonParams.free_air_joint_angles`
  of the gesture's finger flexion angle, :func:`dyngrasp.sim.gestures.joint_targets`) and stops
  independently at the first step where one of its collision geoms touches the object or the
  table (MuJoCo contact distance < 0). **Stop convention**: the *touching* configuration is
  kept, with the crossing refined by bisection between the last free step and the first
  touching one (``n_bisect`` halvings, 1/480 of the q range by default: roughly 0.3 mm of
  fingertip travel), so the contacts exist (MuJoCo reports them only for dist <= 0) and the
  penetration is a fraction of a millimetre. The digits of this hand do not collide with each
  other, so stopping them independently is exact.
* :class:`StaticGraspPlanner` -- uniform random poses about the object's true centre of mass
  in the paper's action space (``phi`` over the full circle), autograsp, score ``Q1``; then
  simulated annealing (Gaussian steps shrinking with a geometric cooling schedule) from the
  best samples. The plan is executed with ``q = 1`` (fingers commanded fully closed, so that
  they stop on the object and squeeze, like autograsp + squeeze); the kinematic stop ``q`` of
  each digit is recorded separately.
* :func:`static_q1_vs_mu` -- the best static ``Q1`` re-planned for each friction coefficient.
* :func:`kinematic_state` -- an ``MjData`` with the hand at the plan's pose and the fingers in
  their kinematic closure, for rendering.

What it assumes (and the dynamic pipeline does not)
---------------------------------------------------
* The object model and its true pose are known (as in GraspIt!); the reference point of the
  action (``plan.centroid``) is the true centre of mass ``data.body("object").xipos`` of the
  settled state, not the perceived centroid.
* Quasi-static, rigid contacts; the object does not move while the hand closes; no gravity,
  no actuator limits, no approach dynamics. Table contacts never count as grasp contacts (the
  table only blocks digits and rules out poses); contact points below ``z = 1 mm`` are dropped
  as well (the face resting on the table cannot be touched).
* Friction: by default the per-contact coefficient MuJoCo reports, which is the hand geom's
  sliding friction (hand geoms have the higher ``priority``): pads 1.2, phalanges 1.0, palm
  0.8, nails 0.3, whatever the object's; or one ``mu`` for all contacts.
* Poses whose *open* hand penetrates the table or the object by more than
  ``open_penetration_tol`` (1 mm) are invalid. With ``check_approach`` (default) a pose is
  also invalid when the open hand would touch table or object at the heights of the
  episode's straight-down approach (``approach_heights`` above the pose; the highest, 10 cm,
  is exactly :func:`dyngrasp.sim.episode.cpu.pregrasp_collides`), so that every plan is executable by
  :func:`dyngrasp.sim.episode.cpu.run_episode`. GraspIt! itself has no approach check.

Implementation notes: autograsp runs on a private copy of the model in which the table
collides with the hand only (not with the object, whose resting contacts are irrelevant here);
the planner skips the 6-D convex hull of Q1 for candidates that an upper bound (the support
function of the wrench set along directions of earlier hulls' nearest facets) proves cannot be
accepted, which leaves the search's result unchanged.

Units: SI (m, rad); ``Q1`` is per unit total normal force with torques divided by
``torque_scale`` (m), the object's largest distance from its centre of mass to its surface
mesh vertices. Randomness: only through the ``numpy.random.Generator`` passed to
:meth:`StaticGraspPlanner.plan`; the result is a deterministic function of it.
"""
from __future__ import annotations

import copy
import time
from dataclasses import dataclass, field

import mujoco
import numpy as np

from dyngrasp.sim import arm, gestures, hand, quality
from dyngrasp.sim.actions import ActionSpace
from dyngrasp.sim.actions import wrist_pose
from dyngrasp.sim.scene import Scene, set_wrist_pose

PARTS: tuple[str, ...] = hand.DIGITS + ("palm",)
"""Hand parts: the five digits (index, middle, ring, little, thumb) and the static rest
(palm, wrist, thumb base: geoms that do not move when ``q`` changes)."""
_COORD = {"index": "index", "middle": "middle", "ring": "ring", "little": "little", "thumb": "thumb_fe"}
_N_DIGITS = len(hand.DIGITS)
_PALM = _N_DIGITS  # part index of the static geoms
_KIND_OBJECT, _KIND_TABLE = 1, 2


# --------------------------------------------------------------------------- kinematic closure

@dataclass
class KinematicGrasp:
    """The result of :func:`close_kinematically` (autograsp) at one hand pose."""

    gesture: str
    pos: np.ndarray  # hand body position (world, m)
    quat: np.ndarray  # hand body orientation (w, x, y, z)
    valid: bool
    reason: str  # "" when valid, else open_hand_penetrates_table / _object, or approach_collides
    joint_angles: dict  # final angle of each digit joint and of thumb_aa [rad]
    stop_q: dict  # per digit: the q at which it stopped (1.0 if it reached its q = 1 target
    #               without touching; digits the gesture does not move: 0.0 if touching, else 1.0)
    stopped_by: dict  # per digit: "object", "table" or "" (not stopped)
    object_digits: tuple  # digits with at least one contact on the object (in the final state)
    points: np.ndarray  # (N, 3) object-hand contact points (world, m), table excluded, z >= min_contact_z
    normals: np.ndarray  # (N, 3) unit contact normals pointing into the object
    mu: np.ndarray  # (N,) MuJoCo's friction coefficient of each contact
    parts: tuple  # (N,) the hand part of each contact (a digit name or "palm")
    max_open_penetration: float  # deepest open-hand penetration into table or object [m]

    @property
    def contacts(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self.points, self.normals, self.mu

    @property
    def n_object_digits(self) -> int:
        return len(self.object_digits)


class KinematicCloser:
    """Autograsp for one compiled scene (precomputed index tables and a scratch ``MjData``).

    The object (and anything else that is not the hand) stays where :meth:`set_world` put it;
    only the hand's qpos is written, and only ``mj_kinematics`` + ``mj_collision`` are run.
    """

    def __init__(self, model: mujoco.MjModel, n_steps: int = 30, n_bisect: int = 4,
                 open_penetration_tol: float = 0.001, min_contact_z: float = 0.001):
        if int(n_steps) < 1:
            raise ValueError(f"n_steps must be >= 1, got {n_steps}")
        if int(n_bisect) < 0:
            raise ValueError(f"n_bisect must be >= 0, got {n_bisect}")
        if not open_penetration_tol >= 0:
            raise ValueError(f"open_penetration_tol must be >= 0, got {open_penetration_tol}")
        # a private copy of the model in which the table collides with the hand only: the
        # object's resting contacts are irrelevant here and cost a convex collision per call
        self.model = m = copy.copy(model)
        self.n_steps, self.n_bisect = int(n_steps), int(n_bisect)
        self.open_tol, self.min_z = float(open_penetration_tol), float(min_contact_z)
        self.data = mujoco.MjData(m)
        self.arm = arm.Arm(m)
        self.aa_adr = int(m.jnt_qposadr[m.joint("thumb_aa").id])
        self.joint_names = [j for d in hand.DIGITS for j in hand.FINGER_JOINTS[d]]
        self.digit_adr = np.array([[m.jnt_qposadr[m.joint(j).id] for j in hand.FINGER_JOINTS[d]]
                                   for d in hand.DIGITS])  # (5, 3)
        rng_ = np.array([[m.jnt_range[m.joint(j).id] for j in hand.FINGER_JOINTS[d]] for d in hand.DIGITS])
        self.j_lo, self.j_hi = rng_[..., 0], rng_[..., 1]
        # hand part of every geom: digit index, _PALM for the static hand geoms, -1 elsewhere
        root = m.body("hand").id
        digit_of_joint = {m.joint(j).id: i for i, d in enumerate(hand.DIGITS) for j in hand.FINGER_JOINTS[d]}
        body_part = np.full(m.nbody, -1)
        for b in range(m.nbody):
            part, x = -1, b
            in_hand = False
            while x > 0:
                for jid in range(m.body_jntadr[x], m.body_jntadr[x] + m.body_jntnum[x]):
                    if jid in digit_of_joint and part < 0:
                        part = digit_of_joint[jid]
                if x == root:
                    in_hand = True
                    break
                x = m.body_parentid[x]
            if in_hand:
                body_part[b] = part if part >= 0 else _PALM
        collides = (m.geom_contype != 0) | (m.geom_conaffinity != 0)
        self.geom_part = np.where(collides, body_part[m.geom_bodyid], -1)
        ob = m.body("object").id
        self.geom_kind = np.zeros(m.ngeom, int)
        self.geom_kind[m.geom_bodyid == ob] = _KIND_OBJECT
        self.geom_kind[m.geom("table").id] = _KIND_TABLE
        tab = m.geom("table").id
        hand_bits = int(np.bitwise_or.reduce(m.geom_contype[self.geom_part >= 0]))
        if not np.any(m.geom_contype[m.geom_bodyid == ob] & hand_bits):
            m.geom_contype[tab], m.geom_conaffinity[tab] = 0, hand_bits
        # one lookup per contact: code = 4 * hand part + kind of the other side (-1: irrelevant pair)
        gp, gk = self.geom_part, self.geom_kind
        lut = np.full((m.ngeom, m.ngeom), -1, np.int64)
        h1 = (gp[:, None] >= 0) & (gk[None, :] > 0)
        lut[h1] = (4 * gp[:, None] + gk[None, :])[h1]
        lut.T[h1] = (4 * gp[:, None] + gk[None, :])[h1]
        self._lut = lut
        # joint angles are affine in q along the free-air path: angles(q) = a0 + q a1 (per gesture)
        params = hand.tendon_params(m)
        self._paths = {}
        for g in gestures.GESTURES:
            t0, t1 = gestures.joint_targets(g, 0.0), gestures.joint_targets(g, 1.0)
            a0 = np.array([params[d].free_air_joint_angles(t0[_COORD[d]]) for d in hand.DIGITS])
            a1 = np.array([params[d].free_air_joint_angles(t1[_COORD[d]]) for d in hand.DIGITS]) - a0
            self._paths[g] = (a0, a1, float(t0["thumb_aa"]))
        # joint angles of every digit on the q grid of the stepping phase: (n_steps + 1, 5, 3)
        grid = np.arange(self.n_steps + 1) / self.n_steps
        self._grid = {g: np.stack([self.angles(g, np.full(_N_DIGITS, q)) for q in grid]) for g in gestures.GESTURES}
        self._moving = {g: np.abs(self._paths[g][1]).max(axis=1) > 0 for g in gestures.GESTURES}
        self._rows = np.arange(_N_DIGITS)

    # ----------------------------------------------------------------- low level
    def set_world(self, qpos: np.ndarray) -> None:
        """Freeze everything but the hand at ``qpos`` (e.g. ``data.qpos`` of a settled scene)."""
        self.data.qpos[:] = qpos

    def angles(self, gesture: str, qs) -> np.ndarray:
        """Joint angles (5, 3) of the digits at per-digit ``qs`` (5,), clipped to joint ranges."""
        a0, a1, _ = self._paths[gesture]
        return np.clip(a0 + np.asarray(qs, float)[:, None] * a1, self.j_lo, self.j_hi)

    def _set_hand(self, pos, quat, gesture):
        d = self.data
        d.qpos[self.arm.qadr] = arm.joint_values(pos, quat)
        d.qpos[self.aa_adr] = self._paths[gesture][2]

    def _run(self, angles) -> None:
        m, d = self.model, self.data
        d.qpos[self.digit_adr] = angles
        mujoco.mj_kinematics(m, d)
        mujoco.mj_collision(m, d)

    def _codes(self):
        """(code, dist, contact index) of the hand-object/table contacts of the last collision."""
        d = self.data
        if d.ncon == 0:
            e = np.zeros(0, np.int64)
            return e, np.zeros(0), e
        geom = d.contact.geom
        code = self._lut[geom[:, 0], geom[:, 1]]
        sel = np.nonzero(code >= 0)[0]
        return code[sel], d.contact.dist[sel], sel

    def _collide(self, gesture, qs):
        """Collide with the digits at per-digit ``qs``: (hand part, kind of the other side, dist,
        contact index) of every hand-object/table contact."""
        self._run(self.angles(gesture, qs))
        code, dist, sel = self._codes()
        return code >> 2, code & 3, dist, sel

    def _touched(self, angles) -> np.ndarray:
        """Which digits touch object or table (dist < 0) with the digits at ``angles`` (5, 3)."""
        self._run(angles)
        touch = np.zeros(_N_DIGITS + 1, bool)
        d = self.data
        if d.ncon:
            geom = d.contact.geom
            code = self._lut[geom[:, 0], geom[:, 1]]
            touch[code[(code >= 0) & (d.contact.dist < 0)] >> 2] = True
        return touch[:_N_DIGITS]

    # ----------------------------------------------------------------- autograsp
    def close(self, gesture: str, pos, quat, approach_heights=()) -> KinematicGrasp:
        """Autograsp at the hand pose (pos, quat); see :func:`close_kinematically`."""
        gestures.check_gesture(gesture)
        pos = np.asarray(pos, float)
        quat = np.asarray(quat, float)
        n = self.n_steps
        self._set_hand(pos, quat, gesture)
        zero = np.zeros(_N_DIGITS)
        part, kind, dist, _ = self._collide(gesture, zero)
        pen = float(max(0.0, -dist.min())) if len(dist) else 0.0
        if pen > self.open_tol:
            i = int(np.argmin(dist))
            reason = "open_hand_penetrates_table" if kind[i] == _KIND_TABLE else "open_hand_penetrates_object"
            return self._invalid(gesture, pos, quat, reason, pen)
        for h in approach_heights:  # the episode's straight-down approach with the open hand
            self._set_hand(pos + np.array([0.0, 0.0, float(h)]), quat, gesture)
            _, _, dist_h, _ = self._collide(gesture, zero)
            if len(dist_h) and dist_h.min() < 0:
                return self._invalid(gesture, pos, quat, "approach_collides", pen)
        if len(approach_heights):
            self._set_hand(pos, quat, gesture)
        touch0 = np.zeros(_N_DIGITS + 1, bool)
        touch0[part[dist < 0]] = True
        stopped = touch0[:_N_DIGITS].copy()
        kstop = np.full(_N_DIGITS, n)  # grid step each digit stands at
        kstop[stopped] = 0
        # digits the gesture does not move (precision: ring, little) stay where they are
        done = stopped | ~self._moving[gesture]
        grid, rows = self._grid[gesture], self._rows
        for k in range(1, n + 1):
            if done.all():
                break
            ks = np.where(stopped, kstop, k)
            t = self._touched(grid[ks, rows]) & ~stopped
            kstop[t] = k
            stopped |= t
            done |= t
        hi = kstop / n  # first touching q (1.0: never touched)
        lo = np.maximum(kstop - 1, 0) / n  # last free q
        refine = stopped & (kstop > 0)
        for _ in range(self.n_bisect if refine.any() else 0):
            mid = 0.5 * (lo + hi)
            t = self._touched(self.angles(gesture, np.where(refine, mid, hi)))
            hit = refine & t
            miss = refine & ~t
            hi[hit] = mid[hit]
            lo[miss] = mid[miss]
        return self._result(gesture, pos, quat, hi, stopped, pen)

    def _invalid(self, gesture, pos, quat, reason, pen) -> KinematicGrasp:
        qs = np.zeros(_N_DIGITS)
        e3 = np.zeros((0, 3))
        return KinematicGrasp(gesture=gesture, pos=pos, quat=quat, valid=False, reason=reason,
                              joint_angles=self._joint_dict(gesture, qs),
                              stop_q={d: 0.0 for d in hand.DIGITS}, stopped_by={d: "" for d in hand.DIGITS},
                              object_digits=(), points=e3, normals=e3, mu=np.zeros(0), parts=(),
                              max_open_penetration=pen)

    def _joint_dict(self, gesture, qs) -> dict:
        ang = self.angles(gesture, qs).ravel()
        out = {j: float(a) for j, a in zip(self.joint_names, ang)}
        out["thumb_aa"] = self._paths[gesture][2]
        return out

    def _result(self, gesture, pos, quat, qs, stopped, pen) -> KinematicGrasp:
        d = self.data
        part, kind, dist, sel = self._collide(gesture, qs)
        by = {dg: "" for dg in hand.DIGITS}
        for p, k, ds in zip(part, kind, dist):  # what stopped each digit (table wins a tie: it blocks)
            if p < _N_DIGITS and stopped[p] and ds < 0 and by[hand.DIGITS[p]] != "table":
                by[hand.DIGITS[p]] = "table" if k == _KIND_TABLE else "object"
        obj = kind == _KIND_OBJECT
        sel, part = sel[obj], part[obj]
        if len(sel):
            c = d.contact
            pts = np.array(c.pos[sel], float)
            nrm = np.array(c.frame[sel, :3], float)  # from geom1 to geom2
            flip = self.geom_kind[c.geom[sel, 0]] == _KIND_OBJECT  # geom1 is the object
            nrm[flip] *= -1.0
            mus = np.array(c.friction[sel, 0], float)
            keep = pts[:, 2] >= self.min_z
            pts, nrm, mus, part = pts[keep], nrm[keep], mus[keep], part[keep]
        else:
            pts = nrm = np.zeros((0, 3))
            mus = np.zeros(0)
        parts = tuple(PARTS[p] for p in part)
        digits = tuple(dg for dg in hand.DIGITS if dg in parts)
        return KinematicGrasp(gesture=gesture, pos=pos, quat=quat, valid=True, reason="",
                              joint_angles=self._joint_dict(gesture, qs),
                              stop_q={dg: float(q) for dg, q in zip(hand.DIGITS, qs)}, stopped_by=by,
                              object_digits=digits, points=pts, normals=nrm, mu=mus, parts=parts,
                              max_open_penetration=pen)


def close_kinematically(scene: Scene, data: mujoco.MjData, gesture: str, pos, quat,
                        n_steps: int = 30, n_bisect: int = 4, open_penetration_tol: float = 0.001,
                        min_contact_z: float = 0.001) -> KinematicGrasp:
    """GraspIt!-style autograsp of ``gesture`` with the hand body at ``pos``/``quat`` (world).

    The object (everything but the hand) is frozen at its pose in ``data``, which is not
    modified (a scratch ``MjData`` is used). The open hand (``q = 0``) must not penetrate table
    or object by more than ``open_penetration_tol`` (else ``valid`` is False with the reason).
    Then ``q`` goes 0 -> 1 in ``n_steps``; each digit stops at its first touching step
    (refined by ``n_bisect`` bisections; see the module docstring). Contacts: object-hand,
    table excluded, points below ``min_contact_z`` dropped, normals into the object.
    """
    closer = KinematicCloser(scene.model, n_steps, n_bisect, open_penetration_tol, min_contact_z)
    closer.set_world(data.qpos)
    return closer.close(gesture, pos, quat)


# --------------------------------------------------------------------------- the planner

@dataclass
class StaticPlannerConfig:
    """Search settings of :class:`StaticGraspPlanner` (SI units)."""

    n_samples: int = 200  # uniform random initial poses
    n_anneal: int = 200  # simulated-annealing steps in all (split over n_chains chains)
    n_chains: int = 2  # annealing chains, started from the best samples
    t_initial: float = 0.01  # initial temperature [units of the score ~ Q1]
    t_final: float = 1e-4  # temperature of a chain's last step (geometric cooling)
    step_pos: float = 0.006  # std of the Gaussian position step at t_initial [m]
    step_angle: float = 0.08  # psi and theta step [rad]
    step_phi: float = 0.25  # phi (yaw) step [rad]
    min_step_scale: float = 0.15  # steps shrink as sqrt(T / t_initial), not below this factor
    action_space: ActionSpace = field(default_factory=ActionSpace)  # bounds of x, y, z, psi, theta
    n_close_steps: int = 30  # autograsp steps of q from 0 to 1
    n_bisect: int = 4  # refinement of each digit's stop
    n_edges: int = 8  # friction-cone edges of Q1
    gestures: tuple = gestures.GESTURES
    open_penetration_tol: float = 0.001  # [m]
    min_contact_z: float = 0.001  # contacts below are dropped [m]
    check_approach: bool = True  # reject poses whose straight-down approach collides
    approach_heights: tuple = (0.10, 0.05, 0.025)  # heights above the pose checked [m]
    digit_bonus: float = 0.02  # tie-breaker per touching digit, only among non-force-closure poses
    min_valid_samples: int = 10  # draw further batches of n_samples while fewer initial poses are valid
    max_samples: int = 1000  # ... up to this many initial poses in all

    def __post_init__(self):
        for k in ("n_samples", "n_chains", "n_close_steps", "n_edges", "max_samples"):
            if int(getattr(self, k)) < 1:
                raise ValueError(f"static planner {k} must be >= 1")
        if self.n_anneal < 0:
            raise ValueError("static planner n_anneal must be >= 0")
        if not (self.t_initial > 0 and 0 < self.t_final <= self.t_initial):
            raise ValueError("static planner temperatures need 0 < t_final <= t_initial")
        if isinstance(self.action_space, dict):
            self.action_space = ActionSpace(**self.action_space)
        self.gestures = tuple(gestures.check_gesture(g) for g in self.gestures)
        if not self.gestures:
            raise ValueError("static planner needs at least one gesture")


@dataclass
class StaticPlan:
    """The best grasp the static planner found."""

    gesture: str
    action: np.ndarray  # (7,) (x, y, z, psi, theta, phi, q=1) about ``centroid``
    centroid: np.ndarray  # the reference point of the action: the object's true COM (world, m)
    q1: float
    force_closure: bool  # q1 > 0
    contacts: tuple  # (points (N, 3), inward normals (N, 3), MuJoCo mu (N,))
    mu_q1: np.ndarray  # (N,) the friction coefficients Q1 was computed with
    mu: float | None  # the planning mu (None: MuJoCo's per-contact friction)
    torque_scale: float  # [m]
    stop_q: dict  # kinematic stop q of each digit
    object_digits: tuple
    joint_angles: dict  # kinematic closure (for rendering)
    pos: np.ndarray  # hand body pose
    quat: np.ndarray
    valid: bool  # False only if no valid pose was found at all (then: the least penetrating pose)
    score: float
    n_evaluated: int  # autograsp closures in all (initial poses + annealing steps)
    n_valid: int  # valid initial poses
    n_sampled: int  # random initial poses drawn
    plan_time_s: float

    def as_row(self) -> dict:
        return {"gesture": self.gesture, **{k: float(v) for k, v in zip(("x", "y", "z", "psi", "theta", "phi", "q"),
                                                                          self.action)},
                "q1": self.q1, "force_closure": self.force_closure, "n_contacts": len(self.contacts[0]),
                "n_object_digits": len(self.object_digits), "object_digits": ",".join(self.object_digits),
                "valid": self.valid, "n_evaluated": self.n_evaluated, "n_valid": self.n_valid,
                "n_sampled": self.n_sampled,
                "plan_time_s": self.plan_time_s}


@dataclass
class _Eval:
    gesture: str
    pose: np.ndarray  # (6,)
    grasp: KinematicGrasp
    mu_q1: np.ndarray
    q1: float = np.nan  # nan: not computed (pruned by its upper bound)
    score: float = -np.inf  # -inf: invalid pose
    facets: np.ndarray | None = None  # unit normals of the hull facets nearest the origin

    @property
    def exact(self) -> bool:
        return not np.isnan(self.q1)


_AXES = np.vstack([np.eye(6), -np.eye(6)])
_N_FACETS_KEPT = 8


class _DirectionPool:
    """Unit wrench directions for upper bounds on Q1: the nearest-facet normals of the hulls
    computed so far in one search (most recent first, at most ``size``)."""

    def __init__(self, per_hull: int = 8, size: int = 1024):
        self.per_hull, self.size = per_hull, size
        self._chunks: list[np.ndarray] = []
        self._arr = None

    def add(self, facets) -> None:
        if facets is not None and len(facets):
            self._chunks.append(facets[:self.per_hull])
            self._arr = None

    def array(self) -> np.ndarray | None:
        if not self._chunks:
            return None
        if self._arr is None:
            self._arr = np.vstack(self._chunks[::-1])[:self.size]
        return self._arr


class StaticGraspPlanner:
    """GraspIt!-style planner for the object of ``scene`` in the settled physics ``state``.

    ``state`` is ``mjSTATE_PHYSICS`` (as :func:`dyngrasp.datasets.dataset.physics_state` returns);
    ``obj`` the :class:`dyngrasp.sim.objects.ObjectModel` (defaults to ``scene.obj``). The planner
    knows the object's true pose: its reference point is the true COM.
    """

    def __init__(self, scene: Scene, state: np.ndarray, obj=None,
                 config: StaticPlannerConfig | None = None):
        self.scene = scene
        self.obj = obj if obj is not None else scene.obj
        if self.obj is None:
            raise ValueError("the static planner needs the object model (scene has none)")
        self.config = cfg = config or StaticPlannerConfig()
        m = scene.model
        d = mujoco.MjData(m)
        mujoco.mj_setState(m, d, np.asarray(state, float), mujoco.mjtState.mjSTATE_PHYSICS)
        mujoco.mj_forward(m, d)
        self.com = d.body("object").xipos.copy()
        R = d.body("object").xmat.reshape(3, 3)
        verts = self.obj.mesh.vertices @ R.T + d.body("object").xpos
        self.torque_scale = float(np.linalg.norm(verts - self.com, axis=1).max())
        self.closer = KinematicCloser(m, cfg.n_close_steps, cfg.n_bisect, cfg.open_penetration_tol,
                                      cfg.min_contact_z)
        self.closer.set_world(d.qpos)
        a = cfg.action_space
        self.lo = np.array([a.x[0], a.y[0], a.z[0], a.psi[0], a.theta[0], -np.pi])
        self.hi = np.array([a.x[1], a.y[1], a.z[1], a.psi[1], a.theta[1], np.pi])
        self._approach = tuple(cfg.approach_heights) if cfg.check_approach else ()

    def hand_pose(self, pose6) -> tuple[np.ndarray, np.ndarray]:
        """Hand body (pos, quat) of a pose (x, y, z, psi, theta, phi) about the true COM."""
        return wrist_pose(self.com, pose6)

    def _non_fc_score(self, g: KinematicGrasp) -> float:
        # not force-closure: below every force-closure pose (whose score is Q1 > 0); more
        # touching digits (then more contacts) first
        return -1.0 + self.config.digit_bonus * g.n_object_digits + 1e-4 * min(len(g.points), 20)

    def _wrenches(self, g: KinematicGrasp, mus) -> np.ndarray:
        return quality.contact_wrenches(g.points, g.normals, mus, self.com, self.torque_scale,
                                        self.config.n_edges)

    def evaluate(self, gesture: str, pose6, mu: float | None = None, threshold: float = -np.inf,
                 directions: np.ndarray | None = None) -> _Eval:
        """Autograsp and score one pose (score = Q1 if force-closure, else below 0).

        Q1 (a 6-D convex hull, the expensive part) is skipped when an upper bound proves the
        score cannot exceed ``threshold``: the support function ``max_i w_i . u`` of the wrench
        set in any unit direction ``u`` bounds the inscribed radius from above. The returned
        evaluation then has ``q1 = nan`` and ``score`` = that bound.
        """
        pose6 = np.asarray(pose6, float)
        pos, quat = self.hand_pose(pose6)
        g = self.closer.close(gesture, pos, quat, self._approach)
        return self._score(gesture, pose6, g, mu, threshold, directions)

    def _score(self, gesture, pose6, g: KinematicGrasp, mu, threshold=-np.inf, directions=None) -> _Eval:
        if not g.valid:
            return _Eval(gesture, pose6, g, np.zeros(0), 0.0, -np.inf)
        mus = g.mu if mu is None else np.full(len(g.mu), float(mu))
        if len(g.points) < 2:
            return _Eval(gesture, pose6, g, mus, 0.0, self._non_fc_score(g))
        w = self._wrenches(g, mus)
        dirs = _AXES if directions is None else np.vstack([_AXES, directions])
        ub = float((w @ dirs.T).max(axis=0).min())
        if ub <= 1e-12:  # the origin is not strictly inside the wrench hull: Q1 = 0 exactly
            return _Eval(gesture, pose6, g, mus, 0.0, self._non_fc_score(g))
        if ub <= threshold:
            return _Eval(gesture, pose6, g, mus, np.nan, ub)
        q, facets = quality.wrench_q1(w, _N_FACETS_KEPT)  # Q1 and directions for later bounds
        return _Eval(gesture, pose6, g, mus, q, q if q > 0 else self._non_fc_score(g), facets)

    def plan(self, rng: np.random.Generator, mu: float | None = None, initial=()) -> StaticPlan:
        """Search for the best-``Q1`` grasp (deterministic for a given ``rng`` state).

        ``mu``: one friction coefficient for all contacts (None: MuJoCo's per contact).
        ``initial``: extra candidate ``(gesture, pose6)`` evaluated with the samples (they do
        not draw from ``rng``), e.g. the optima found with another ``mu``.

        Search: ``n_samples`` uniform poses (x, y, z, psi, theta in the action space, phi in
        [-pi, pi)) with a uniformly drawn gesture (further batches while fewer than
        ``min_valid_samples`` are valid, up to ``max_samples``); the ``n_chains`` best start simulated
        annealing chains (``n_anneal`` steps in all; the gesture is kept within a chain).
        A step adds Gaussian noise (``step_*`` times ``max(min_step_scale, sqrt(T / t_initial))``),
        clips to the bounds (phi wraps) and is accepted with the Metropolis rule
        ``exp((s_new - s) / T)``, T cooling geometrically from ``t_initial`` to ``t_final``.
        Poses whose open hand penetrates (or whose approach collides) are rejected. The result
        is exactly that of scoring every candidate with Q1: candidates whose upper bound rules
        them out are not hull-computed (see :meth:`evaluate`).
        """
        if mu is not None and not (np.isfinite(mu) and mu >= 0):
            raise ValueError(f"friction coefficient mu must be >= 0, got {mu}")
        t0 = time.perf_counter()
        evals, n_drawn = self._sample(rng, mu, initial)
        pool = _DirectionPool()
        bound = np.array([e.score for e in evals])
        starts, best = self._chain_starts(evals, bound, mu, pool)
        best, n_anneal = self._anneal(rng, starts, best, mu, pool)
        return self._plan_result(best, mu, n_eval=len(evals) + n_anneal, n_valid=int(np.isfinite(bound).sum()),
                                 n_drawn=n_drawn, t0=t0)

    def _sample(self, rng, mu, initial) -> tuple[list, int]:
        """The initial candidates (``initial`` and uniform draws) scored by their upper bound only."""
        cfg = self.config
        cands = [(gestures.check_gesture(g), np.asarray(p, float)) for g, p in initial]
        # bounds first (every threshold -inf would compute every hull): evaluate with
        # threshold +inf, then compute exact Q1 in the order of the bounds until the bound
        # falls below the n_chains-th best exact score
        evals = [self.evaluate(g, p, mu, threshold=np.inf) for g, p in cands]
        n_drawn = 0
        while n_drawn == 0 or (sum(np.isfinite(e.score) for e in evals) < cfg.min_valid_samples
                               and n_drawn < cfg.max_samples):
            n = int(cfg.n_samples) if n_drawn == 0 else min(int(cfg.n_samples), cfg.max_samples - n_drawn)
            poses = rng.uniform(self.lo, self.hi, size=(n, 6))
            gidx = rng.integers(len(cfg.gestures), size=n)
            batch = [(cfg.gestures[int(i)], p) for i, p in zip(gidx, poses)]
            cands += batch
            evals += [self.evaluate(g, p, mu, threshold=np.inf) for g, p in batch]
            n_drawn += n
        return evals, n_drawn

    def _chain_starts(self, evals, bound, mu, pool) -> tuple[list, "_Eval"]:
        """The ``n_chains`` best candidates by exact Q1 (hulls computed in the order of the bounds only
        while a bound can still beat the chains' worst start), and the best so far."""
        cfg = self.config
        top: list[int] = []
        for i in np.argsort(-bound, kind="stable"):
            if not np.isfinite(bound[i]):
                break
            kth = sorted((evals[j].score for j in top), reverse=True)[cfg.n_chains - 1] \
                if len(top) >= cfg.n_chains else -np.inf
            if bound[i] < kth:
                break
            if not evals[i].exact:
                e = evals[i]
                evals[i] = self._score(e.gesture, e.pose, e.grasp, mu, threshold=kth, directions=pool.array())
                pool.add(evals[i].facets)
                if not evals[i].exact:
                    continue
            top.append(int(i))
        top.sort(key=lambda j: (-evals[j].score, j))
        starts = [evals[j] for j in top[:cfg.n_chains]]
        if starts:
            best = starts[0]
        else:  # no valid pose at all: the least penetrating one, flagged invalid
            best = min(evals, key=lambda e: (e.grasp.reason != "approach_collides", e.grasp.max_open_penetration))
        return starts, best

    def _anneal(self, rng, starts, best, mu, pool) -> tuple["_Eval", int]:
        """Simulated annealing from each start; the best candidate met and the number of evaluations."""
        cfg = self.config
        n_eval = 0
        per_chain = cfg.n_anneal // max(len(starts), 1) if starts else 0
        sigma = np.array([cfg.step_pos] * 3 + [cfg.step_angle] * 2 + [cfg.step_phi])
        for c, start in enumerate(starts):
            steps = per_chain + (1 if c < cfg.n_anneal - per_chain * len(starts) else 0)
            cur = start
            for k in range(steps):
                T = cfg.t_initial * (cfg.t_final / cfg.t_initial) ** (k / max(steps - 1, 1))
                scale = max(cfg.min_step_scale, np.sqrt(T / cfg.t_initial))
                step = rng.normal(size=6) * sigma * scale
                u = rng.random()  # drawn every step, so the stream does not depend on outcomes
                # Metropolis: accept iff s_new > s + T ln u (this includes every s_new >= s)
                thr = cur.score + T * np.log(u) if u > 0 else -np.inf
                p = cur.pose + step
                p[:5] = np.clip(p[:5], self.lo[:5], self.hi[:5])
                p[5] = (p[5] + np.pi) % (2 * np.pi) - np.pi
                e = self.evaluate(cur.gesture, p, mu, threshold=thr, directions=pool.array())
                n_eval += 1
                pool.add(e.facets)
                if not (np.isfinite(e.score) and e.exact) or not (e.score > thr or e.score >= cur.score):
                    continue
                cur = e
                if e.score > best.score:
                    best = e
        return best, n_eval

    def _plan_result(self, best, mu, n_eval: int, n_valid: int, n_drawn: int, t0: float) -> StaticPlan:
        cfg = self.config
        g = best.grasp
        q1 = 0.0
        if g.valid and len(g.points):  # the reported value: recomputed by quality.q1 itself
            q1 = quality.q1(g.points, g.normals, best.mu_q1, self.com, self.torque_scale, cfg.n_edges)
        action = np.concatenate([best.pose, [1.0]])
        return StaticPlan(gesture=best.gesture, action=action, centroid=self.com.copy(), q1=float(q1),
                          force_closure=bool(q1 > 0), contacts=(g.points, g.normals, g.mu),
                          mu_q1=best.mu_q1, mu=None if mu is None else float(mu),
                          torque_scale=self.torque_scale, stop_q=dict(g.stop_q),
                          object_digits=g.object_digits, joint_angles=dict(g.joint_angles),
                          pos=g.pos, quat=g.quat, valid=g.valid, score=best.score,
                          n_evaluated=n_eval, n_valid=n_valid, n_sampled=n_drawn,
                          plan_time_s=time.perf_counter() - t0)


# --------------------------------------------------------------------------- studies and drawing

def static_q1_vs_mu(planner: StaticGraspPlanner, mus, rng_seed: int = 0, warm_start: bool = True) -> list[dict]:
    """The Q1 of the best static grasp re-planned for each friction coefficient in ``mus``.

    Every ``mu`` is planned from ``default_rng(rng_seed)`` (same initial samples). With
    ``warm_start`` the optima found for the smaller ``mu`` values are added as extra
    candidates, which makes the result non-decreasing in ``mu`` (Q1 of a fixed contact set
    cannot decrease with friction: the larger linearised cones contain the smaller ones).
    Rows are returned in the order of ``mus``.
    """
    mus = [float(m) for m in mus]
    rows = {}
    found = []
    for i in sorted(range(len(mus)), key=lambda i: mus[i]):
        p = planner.plan(np.random.default_rng(rng_seed), mu=mus[i], initial=list(found) if warm_start else ())
        found.append((p.gesture, p.action[:6].copy()))
        rows[i] = {"mu": mus[i], **p.as_row()}
    return [rows[i] for i in range(len(mus))]


def kinematic_state(scene: Scene, state: np.ndarray, plan: StaticPlan) -> mujoco.MjData:
    """An ``MjData`` of the settled ``state`` with the hand at the plan's pose and its fingers in
    the kinematic closure (for rendering; ``mj_forward`` has been run)."""
    m = scene.model
    d = mujoco.MjData(m)
    mujoco.mj_setState(m, d, np.asarray(state, float), mujoco.mjtState.mjSTATE_PHYSICS)
    set_wrist_pose(m, d, plan.pos, plan.quat, teleport=True)
    for j, a in plan.joint_angles.items():
        d.joint(j).qpos[0] = a
    mujoco.mj_forward(m, d)
    return d


__all__ = ["KinematicGrasp", "KinematicCloser", "close_kinematically", "StaticPlannerConfig", "StaticPlan",
           "StaticGraspPlanner", "static_q1_vs_mu", "kinematic_state", "PARTS"]
