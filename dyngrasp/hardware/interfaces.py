"""The three devices the protocol drives, as small interfaces, and what they return.

Each backend (the MuJoCo twin of :mod:`.twin`, the Kinova arm of :mod:`.kortex`, the serial
hand of :mod:`.serial_hand`, the RealSense camera of :mod:`.realsense`) implements one of
these; the protocol (:mod:`.protocol`) and the notebook only ever see the interfaces, so
``backend: twin | real`` is the one thing that changes between a rehearsal and a real run.

Units: metres, seconds, radians; poses are 4 x 4 transforms (:mod:`.transforms`), arm poses in
the arm's base frame.
"""
from __future__ import annotations

import abc
import functools
from dataclasses import dataclass, field

import numpy as np

from dyngrasp.sim import hand as hand_mod

HAND_ACTUATORS = hand_mod.ACTUATORS
"""The hand's six actuators (index, middle, ring, little, thumb_aa, thumb_fe), in protocol order."""
FINGERS = ("index", "middle", "ring", "little")


# -- the hand's set-points: each actuator's control range of the model (assets/hand/hand.xml) mapped
#    to [0, 1]; a real hand's firmware maps [0, 1] to its motor's range the same way (serial protocol)

@functools.cache
def _hand_model():
    return hand_mod.hand_spec().compile()


@functools.cache
def _hand_ranges() -> dict[str, tuple[float, float]]:
    m = _hand_model()
    return {a: tuple(float(v) for v in m.actuator(a).ctrlrange) for a in HAND_ACTUATORS}


def normalise(ctrl: dict[str, float]) -> dict[str, float]:
    """Actuator controls (the model's units) as normalised [0, 1] set-points of their range."""
    r = _hand_ranges()
    return {a: (float(v) - r[a][0]) / (r[a][1] - r[a][0]) for a, v in ctrl.items()}


def denormalise(targets: dict[str, float]) -> dict[str, float]:
    r = _hand_ranges()
    out = {}
    for a, v in targets.items():
        if a not in r:
            raise ValueError(f"unknown hand actuator {a!r}; expected {', '.join(HAND_ACTUATORS)}")
        if not (np.isfinite(v) and -1e-9 <= v <= 1 + 1e-9):
            raise ValueError(f"hand set-point {a} = {v} outside [0, 1]")
        out[a] = r[a][0] + float(np.clip(v, 0, 1)) * (r[a][1] - r[a][0])
    return out


def gesture_targets(gesture: str, q: float) -> dict[str, float]:
    """The six normalised set-points of ``gesture`` at ``q`` (Table 1 through the hand model)."""
    return normalise(hand_mod.gesture_controls(_hand_model(), gesture, q))


class HardwareError(RuntimeError):
    """A device reported a fault, did not answer, or answered something unexpected."""


class MissingDependency(ImportError):
    """An optional package of a real backend is not installed (the message says how to)."""


def require(module: str, backend: str, how: str):
    """Import ``module`` for ``backend`` or raise :class:`MissingDependency` saying ``how`` to get it."""
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise MissingDependency(f"the {backend} backend needs the Python package '{module}', which is not "
                                f"installed: {how} (README, 'Running on the real robot')") from exc


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole intrinsics of a depth image (pixels); OpenCV convention (x right, y down)."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    distortion: tuple = (0.0, 0.0, 0.0, 0.0, 0.0)  # OpenCV (k1, k2, p1, p2, k3) of the image

    def __post_init__(self):
        if self.width <= 0 or self.height <= 0 or not (self.fx > 0 and self.fy > 0):
            raise ValueError(f"bad camera intrinsics {self}")
        object.__setattr__(self, "distortion", tuple(float(v) for v in self.distortion))
        if len(self.distortion) != 5:
            raise ValueError("camera distortion must be the 5 OpenCV coefficients (k1, k2, p1, p2, k3)")

    @property
    def distorted(self) -> bool:
        return any(v != 0.0 for v in self.distortion)

    def matrix(self) -> np.ndarray:
        return np.array([[self.fx, 0, self.cx], [0, self.fy, self.cy], [0, 0, 1.0]])


@dataclass
class DepthFrame:
    """One metric depth image [m] (0 where the sensor has no value), its intrinsics and time."""

    depth: np.ndarray  # (height, width) float32 metres along the optical axis, 0 = no data
    intrinsics: Intrinsics
    timestamp: float  # seconds (device clock for real cameras, simulation time for the twin)

    def __post_init__(self):
        self.depth = np.asarray(self.depth, np.float32)
        if self.depth.shape != (self.intrinsics.height, self.intrinsics.width):
            raise ValueError(f"depth image {self.depth.shape} does not match the intrinsics "
                             f"{(self.intrinsics.height, self.intrinsics.width)}")


@dataclass
class HandReading:
    """The hand's six motors: positions normalised to [0, 1] of their range, and efforts."""

    positions: np.ndarray  # (6,) in HAND_ACTUATORS order
    efforts: np.ndarray  # (6,) in ``effort_unit``
    effort_unit: str  # "N" (tendon force, twin) or "A" (motor current, serial firmware)
    timestamp: float


@dataclass
class ArmState:
    pose: np.ndarray  # 4 x 4, the hand frame in the base frame (measured)
    fault: str = ""  # "" when the arm is ready; else what the controller reports
    wrench: np.ndarray = field(default_factory=lambda: np.zeros(6))  # external force (N), torque (N m)
    timestamp: float = 0.0


class Arm(abc.ABC):
    """The arm: move the hand frame to a pose with a speed limit, stop, read the state."""

    @abc.abstractmethod
    def move_to(self, pose: np.ndarray, speed: float, stop_force: float | None = None) -> "MoveResult":
        """Straight Cartesian move of the hand frame to ``pose`` (base frame) at most at ``speed`` m/s.

        With ``stop_force`` (N) it is a guarded move: the arm stops as soon as the external
        force at the wrist exceeds it. Returns when the motion has ended.
        """

    @abc.abstractmethod
    def stop(self) -> None:
        """Stop moving now and hold the current pose."""

    @abc.abstractmethod
    def state(self) -> ArmState:
        ...

    @abc.abstractmethod
    def clear_faults(self) -> None:
        ...

    def reachable(self, pose: np.ndarray) -> bool:
        """Whether the arm's kinematics can reach ``pose`` (base frame). The twin's wrist has no
        joint limits (its reach is the safety guard's distance check); Kortex asks its inverse
        kinematics."""
        return True

    def close(self) -> None:  # noqa: B027 (optional)
        pass


@dataclass
class MoveResult:
    reached: bool  # the measured pose is within tolerance of the target
    stopped_by_force: bool  # a guarded move that stopped on contact
    pose: np.ndarray  # measured at the end (base frame)
    duration_s: float


class Hand(abc.ABC):
    """The hand: six motor set-points (normalised), a gesture's pre-shape and closure.

    Backends implement :meth:`set_targets`, :meth:`read` and :meth:`stop`; the gesture motions
    are the same for every backend: Table 1's targets through :func:`gesture_targets`, the
    fingers closing before the thumb (the simulated episode's order).
    """

    def preshape(self, gesture: str, duration_s: float = 0.5) -> None:
        """Open the fingers (q = 0) with the thumb ab/adducted for ``gesture``."""
        self.set_targets(gesture_targets(gesture, 0.0), duration_s)

    def close_to(self, gesture: str, q: float, fingers_s: float = 0.25, thumb_s: float = 0.25) -> None:
        """Close to ``q`` of ``gesture``: the four fingers, then the thumb's flexion."""
        t = gesture_targets(gesture, q)
        self.set_targets({f: t[f] for f in FINGERS}, fingers_s)
        self.set_targets({"thumb_fe": t["thumb_fe"]}, thumb_s)

    def open(self, gesture: str, duration_s: float = 0.5) -> None:
        self.preshape(gesture, duration_s)

    @abc.abstractmethod
    def set_targets(self, targets: dict[str, float], duration_s: float) -> None:
        """Ramp the named actuators to ``targets`` (normalised [0, 1]) over ``duration_s``; returns when done."""

    @abc.abstractmethod
    def read(self) -> HandReading:
        ...

    @abc.abstractmethod
    def stop(self) -> None:
        """Hold the motors where they are."""

    def close(self) -> None:  # noqa: B027
        pass


class DepthCamera(abc.ABC):
    @abc.abstractmethod
    def capture(self) -> DepthFrame:
        ...

    def capture_color(self) -> tuple[np.ndarray, Intrinsics]:
        """A greyscale image (uint8) registered with the depth, and its intrinsics (calibration)."""
        raise NotImplementedError(f"{type(self).__name__} has no colour stream")

    def close(self) -> None:  # noqa: B027
        pass
