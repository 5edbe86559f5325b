"""The underactuated anthropomorphic hand: model, actuation and state read-out.

The model is ``assets/hand/hand.xml`` (documented in ``assets/hand/README.md``).
Six actuators: one position servo on the flexion tendon of each digit (index,
middle, ring, little, thumb) and one position servo on the thumb ab/adduction
joint. This module turns the gesture targets of Table 1 into actuator controls
and reads the finger flexion angles back from a simulation, always by name.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass
import mujoco
import numpy as np

from dyngrasp.sim import gestures
from dyngrasp.infra.paths import HAND_XML

DIGITS: tuple[str, ...] = ("index", "middle", "ring", "little", "thumb")
FINGER_JOINTS: dict[str, tuple[str, str, str]] = {
    **{d: (f"{d}_mcp", f"{d}_pip", f"{d}_dip") for d in ("index", "middle", "ring", "little")},
    "thumb": ("thumb_cmc_fe", "thumb_mcp", "thumb_ip"),
}
TENDONS: dict[str, str] = {d: f"{d}_flex" for d in DIGITS}
ACTUATORS: tuple[str, ...] = ("index", "middle", "ring", "little", "thumb_aa", "thumb_fe")
"""Actuator names; equal to :data:`dyngrasp.sim.gestures.COORDINATES`."""
_COORD_DIGIT = {"index": "index", "middle": "middle", "ring": "ring", "little": "little",
                "thumb_fe": "thumb"}


def hand_spec() -> mujoco.MjSpec:
    """A fresh ``MjSpec`` of the hand alone (free-floating, no scene): a copy of the file's
    parsed spec, parsed again whenever the file changes (path, size or modification time)."""
    if not HAND_XML.is_file():
        raise FileNotFoundError(f"hand model not found: {HAND_XML}")
    st = HAND_XML.stat()
    return _parsed_hand_spec(str(HAND_XML), st.st_size, st.st_mtime_ns).copy()


@functools.lru_cache(maxsize=4)
def _parsed_hand_spec(path: str, size: int, mtime_ns: int) -> mujoco.MjSpec:
    return mujoco.MjSpec.from_file(path)


@functools.cache
def _hand_model() -> mujoco.MjModel:
    return hand_spec().compile()


def grasp_center_local() -> np.ndarray:
    """The hand reference point (site ``grasp_center``) in the hand frame [m]."""
    m = _hand_model()
    return m.site("grasp_center").pos.copy()


def hand_mass() -> float:
    """Mass of the whole hand [kg] (what the arm carries)."""
    m = _hand_model()
    return float(m.body_subtreemass[m.body("hand").id])


@dataclass(frozen=True)
class TendonParams:
    """Static parameters of one digit's flexion tendon, read from a compiled model."""

    coefs: np.ndarray  # pulley radius of each joint [m]
    stiffness: np.ndarray  # joint spring stiffness [N m / rad]
    springref: np.ndarray  # joint spring reference angle [rad]
    kp: float  # actuator stiffness [N / m of tendon]

    @property
    def radius_sum(self) -> float:
        return float(self.coefs.sum())

    def free_air_control(self, theta: float) -> float:
        """Tendon control that holds finger flexion angle ``theta`` in free air.

        In free air (gravity compensated) the tendon tension ``T`` balances the
        joint springs: ``k_i (q_i - ref_i) = r_i T``. The servo pulls with
        ``T = kp (ctrl - L)``; solving for ``ctrl`` gives an exact feed-forward,
        so the finger angle reaches its target instead of stopping short by the
        servo's steady-state error. With an object in the way the same control
        makes the servo squeeze: the closer the finger is held from its target,
        the larger the tendon force (up to the actuator's force limit).
        """
        r, k = self.coefs, self.stiffness
        L = theta * self.radius_sum
        compliance = float(np.sum(r * r / k))
        # L = sum r_i (ref_i + r_i T / k_i)  ->  T = (L - sum r_i ref_i) / compliance
        tension = (L - float(np.sum(r * self.springref))) / compliance
        return L + tension / self.kp

    def free_air_joint_angles(self, theta: float) -> np.ndarray:
        """Joint angles of the digit at finger flexion angle ``theta`` in free air."""
        r, k = self.coefs, self.stiffness
        compliance = float(np.sum(r * r / k))
        tension = (theta * self.radius_sum - float(np.sum(r * self.springref))) / compliance
        return self.springref + r * tension / k


def tendon_params(model: mujoco.MjModel) -> dict[str, TendonParams]:
    """Per-digit tendon parameters of a compiled model containing the hand."""
    out = {}
    for d in DIGITS:
        t = model.tendon(TENDONS[d])
        tid = t.id
        adr, num = int(model.tendon_adr[tid]), int(model.tendon_num[tid])
        coefs = np.array(model.wrap_prm[adr:adr + num], dtype=float)
        jids = [int(j) for j in model.wrap_objid[adr:adr + num]]
        names = tuple(mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in jids)
        if names != FINGER_JOINTS[d]:
            raise ValueError(f"tendon {TENDONS[d]} couples {names}, expected {FINGER_JOINTS[d]}")
        stiff = np.array([model.jnt_stiffness[j] for j in jids], dtype=float)
        ref = np.array([model.qpos_spring[model.jnt_qposadr[j]] for j in jids], dtype=float)
        act = model.actuator("thumb_fe" if d == "thumb" else d)
        out[d] = TendonParams(coefs=coefs, stiffness=stiff, springref=ref, kp=float(act.gainprm[0]))
    return out


def gesture_controls(model: mujoco.MjModel, gesture: str, q: float) -> dict[str, float]:
    """Actuator controls (by actuator name) that realise Table 1's targets.

    Tendon actuators get the free-air feed-forward control for the target finger
    flexion angle (see :meth:`TendonParams.free_air_control`); the thumb
    ab/adduction servo gets its joint angle directly.
    """
    targets = gestures.joint_targets(gesture, q)
    params = tendon_params(model)
    ctrl = {}
    for coord, value in targets.items():
        if coord == "thumb_aa":
            ctrl[coord] = value
        else:
            ctrl[coord] = params[_COORD_DIGIT[coord]].free_air_control(value)
    for name, value in ctrl.items():
        lo, hi = model.actuator(name).ctrlrange
        if not lo - 1e-12 <= value <= hi + 1e-12:
            raise ValueError(f"control {value:.4g} for actuator {name!r} outside its ctrlrange "
                             f"[{lo:.4g}, {hi:.4g}] (gesture {gesture}, q={q})")
    return ctrl


def apply_controls(model: mujoco.MjModel, data: mujoco.MjData, ctrl: dict[str, float]) -> None:
    """Write a ``{actuator name: control}`` dict into ``data.ctrl`` by name."""
    for name, value in ctrl.items():
        data.actuator(name).ctrl[0] = value


def finger_angles(model: mujoco.MjModel, data: mujoco.MjData) -> dict[str, float]:
    """Current value of the six actuated coordinates (the quantities of Table 1)."""
    params = tendon_params(model)
    out = {}
    for coord in gestures.COORDINATES:
        if coord == "thumb_aa":
            out[coord] = float(data.joint("thumb_aa").qpos[0])
        else:
            d = _COORD_DIGIT[coord]
            out[coord] = float(data.tendon(TENDONS[d]).length[0]) / params[d].radius_sum
    return out


# --------------------------------------------------------------------------- contacts with the hand

def is_hand_body(model: mujoco.MjModel, b: int) -> bool:
    """True if body ``b`` is the hand or one of its descendants (palm, digits, nails)."""
    root = model.body("hand").id
    while b > 0:
        if b == root:
            return True
        b = model.body_parentid[b]
    return False


def hand_geom_mask(model: mujoco.MjModel) -> np.ndarray:
    """Per geom: whether it belongs to the hand."""
    hand_body = np.array([is_hand_body(model, b) for b in range(model.nbody)])
    return hand_body[model.geom_bodyid]


def body_geom_mask(model: mujoco.MjModel, body: str = "object") -> np.ndarray:
    """Per geom: whether it belongs to body ``body`` (default: the object)."""
    return model.geom_bodyid == model.body(body).id


def contact_mask(mask_a: np.ndarray, mask_b: np.ndarray, geom1: np.ndarray, geom2: np.ndarray) -> np.ndarray:
    """Per contact (its two geoms ``geom1``, ``geom2``): one geom in ``mask_a`` and the other in ``mask_b``.

    The one hand-object contact test: ``contact_mask(hand_geom_mask(m), body_geom_mask(m), g1, g2)``."""
    return (mask_a[geom1] & mask_b[geom2]) | (mask_a[geom2] & mask_b[geom1])
