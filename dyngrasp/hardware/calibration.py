"""Camera-to-table and camera-to-arm-base calibration with a ChArUco board (OpenCV).

1. **Camera to table**: the board lies flat on the table; its pose in the camera
   (``solvePnP`` on the detected ChArUco corners, averaged over a few frames) gives
   ``T_table_camera``. The board *defines* the table frame: origin at the board's centre, x
   along its rows of squares, z up out of the table (:func:`T_table_board`).
2. **Camera to arm base** (eye-to-hand): the board is fixed to the hand; the arm visits a
   set of poses, at each the camera sees the board and the arm reports the hand's pose in its
   base; ``cv2.calibrateHandEye`` (Tsai) solves ``T_base_camera``. Then
   ``T_table_base = T_table_camera @ inv(T_base_camera)``.

The result (:class:`Calibration`) is saved as JSON with its date and residuals: the RMS
reprojection error of the table views [px] and the hand-eye consistency (how far the board's
pose on the hand, recomputed from each view, scatters: mm and degrees). :func:`load` refuses a
calibration whose residuals are above :class:`CalibrationLimits`: the planner's grasps are
only as good as the camera-to-arm transform (the twin's robustness study shows how fast
success drops with it: ``metrics/hardware_twin.json``).
"""
from __future__ import annotations

import datetime as _dt
import json
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from . import transforms as tf
from .interfaces import Intrinsics

CALIBRATION_VERSION = 1


class CalibrationError(RuntimeError):
    """The board was not found, too few corners were seen, or the residuals are too large."""


@dataclass(frozen=True)
class BoardConfig:
    """The ChArUco board (print it at scale; measure the printed square to set ``square_m``)."""

    squares: tuple = (7, 5)  # squares along x, y
    square_m: float = 0.04
    marker_m: float = 0.03
    dictionary: str = "DICT_5X5_100"
    min_corners: int = 8  # fewer detected ChArUco corners: the view is rejected

    def __post_init__(self):
        if not (0 < self.marker_m < self.square_m):
            raise ValueError("board marker_m must be positive and smaller than square_m")
        if len(self.squares) != 2 or min(self.squares) < 3:
            raise ValueError("board squares must be two counts of at least 3")

    @property
    def size_m(self) -> tuple[float, float]:
        return self.squares[0] * self.square_m, self.squares[1] * self.square_m


@dataclass(frozen=True)
class CalibrationLimits:
    """Largest residuals a calibration may have to be used. Ours: a good ChArUco calibration
    reprojects within a pixel; the hand-eye scatter limits are about what the twin's synthetic
    views give with a few pixels of noise, and the twin's robustness study
    (``metrics/hardware_twin.json``) measures what larger calibration errors cost."""

    reprojection_px: float = 1.0
    hand_eye_mm: float = 3.0
    hand_eye_deg: float = 1.0
    table_view_spread_mm: float = 2.0  # the table views must agree (a board that moved between them)


def _cv2():
    from .interfaces import require

    return require("cv2", "calibration", "pip install opencv-python-headless (it is in environment.lock)")


def board(cfg: BoardConfig):
    cv2 = _cv2()
    d = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, cfg.dictionary))
    return cv2.aruco.CharucoBoard(tuple(cfg.squares), cfg.square_m, cfg.marker_m, d)


def board_image(cfg: BoardConfig, px_per_m: float = 4000.0, margin_px: int = 40) -> np.ndarray:
    """The board as a printable greyscale image, ``px_per_m`` pixels per metre plus a white margin."""
    lx, ly = cfg.size_m
    size = (int(round(lx * px_per_m)) + 2 * margin_px, int(round(ly * px_per_m)) + 2 * margin_px)
    return board(cfg).generateImage(size, marginSize=margin_px, borderBits=1)


def T_table_board(cfg: BoardConfig) -> np.ndarray:
    """The board's OpenCV frame (origin at a corner, x along a row, y down the image, z into the
    board) in the table frame it defines (origin at its centre, z up)."""
    lx, ly = cfg.size_m
    return tf.make(np.diag([1.0, -1.0, -1.0]), [-lx / 2, ly / 2, 0.0])


def synthetic_view(cfg: BoardConfig, intrinsics: Intrinsics, T_cam_board: np.ndarray,
                   rng: np.random.Generator, noise: float = 2.0, background: int = 120,
                   px_per_m: float = 4000.0, margin_px: int = 40) -> np.ndarray:
    """What a pinhole camera sees of the board at ``T_cam_board``: the printed board warped by
    the plane's homography onto a grey background, with Gaussian pixel noise (the twin's colour
    image; a real camera gives :meth:`RealSenseCamera.capture_color`)."""
    cv2 = _cv2()
    img = board_image(cfg, px_per_m, margin_px)
    T = np.asarray(T_cam_board, float)
    H_plane = intrinsics.matrix() @ np.column_stack([T[:3, 0], T[:3, 1], T[:3, 3]])
    s = 1.0 / px_per_m  # board image pixel (centre at integer coordinates) -> board metres
    M = np.array([[s, 0, (0.5 - margin_px) * s], [0, s, (0.5 - margin_px) * s], [0, 0, 1]])
    out = cv2.warpPerspective(img, H_plane @ M, (intrinsics.width, intrinsics.height), flags=cv2.INTER_AREA,
                              borderMode=cv2.BORDER_CONSTANT, borderValue=background)
    out = out.astype(np.float64) + rng.normal(0, noise, out.shape)
    return np.clip(out, 0, 255).astype(np.uint8)


@dataclass
class BoardPose:
    T_cam_board: np.ndarray
    rms_px: float
    n_corners: int


def detect(image: np.ndarray, intrinsics: Intrinsics, cfg: BoardConfig,
           distortion: np.ndarray | None = None) -> BoardPose:
    """The board's pose in the camera from one image; :class:`CalibrationError` if not seen."""
    cv2 = _cv2()
    b = board(cfg)
    img = np.asarray(image)
    if img.ndim == 3:
        img = cv2.cvtColor(img, cv2.COLOR_RGB2GRAY)
    corners, ids, _, _ = cv2.aruco.CharucoDetector(b).detectBoard(img)
    n = 0 if ids is None else len(ids)
    if n < cfg.min_corners:
        raise CalibrationError(f"ChArUco board not found: {n} corners detected (need {cfg.min_corners})")
    obj, imgp = b.matchImagePoints(corners, ids)
    K = intrinsics.matrix()
    dist = np.asarray(intrinsics.distortion if distortion is None else distortion, float)
    ok, rvec, tvec = cv2.solvePnP(obj, imgp, K, dist, flags=cv2.SOLVEPNP_ITERATIVE)
    if not ok:
        raise CalibrationError("solvePnP failed on the detected board")
    proj, _ = cv2.projectPoints(obj, rvec, tvec, K, dist)
    rms = float(np.sqrt(np.mean(np.sum((proj.reshape(-1, 2) - imgp.reshape(-1, 2)) ** 2, axis=1))))
    R, _ = cv2.Rodrigues(rvec)
    return BoardPose(tf.make(R, tvec.ravel()), rms, n)


def calibrate_table(images, intrinsics: Intrinsics, cfg: BoardConfig) -> tuple[np.ndarray, dict]:
    """``T_table_camera`` from views of the board lying on the table (averaged), and residuals."""
    poses = [detect(im, intrinsics, cfg) for im in images]
    if not poses:
        raise CalibrationError("no table view given")
    Ts = [tf.inv(p.T_cam_board) for p in poses]  # T_board_cam
    T_board_cam = _mean_transform(Ts)
    spread = [1000 * np.linalg.norm(T[:3, 3] - T_board_cam[:3, 3]) for T in Ts]
    res = {"table_reprojection_px": float(np.sqrt(np.mean([p.rms_px ** 2 for p in poses]))),
           "table_views": len(poses), "table_corners": int(min(p.n_corners for p in poses)),
           "table_view_spread_mm": float(np.max(spread))}
    return T_table_board(cfg) @ T_board_cam, res


def _mean_transform(Ts) -> np.ndarray:
    """Chordal mean of rigid transforms (mean translation, rotation projected back onto SO(3))."""
    R = np.mean([T[:3, :3] for T in Ts], axis=0)
    U, _, Vt = np.linalg.svd(R)
    Rm = U @ np.diag([1, 1, np.sign(np.linalg.det(U @ Vt))]) @ Vt
    return tf.make(Rm, np.mean([T[:3, 3] for T in Ts], axis=0))


def hand_eye(T_base_hand, images, intrinsics: Intrinsics, cfg: BoardConfig) -> tuple[np.ndarray, dict]:
    """``T_base_camera`` (eye-to-hand) from arm poses and views of the board fixed to the hand."""
    cv2 = _cv2()
    pairs = []
    for T, im in zip(T_base_hand, images):
        try:
            pairs.append((np.asarray(T, float), detect(im, intrinsics, cfg)))
        except CalibrationError:
            continue  # a view without the board is skipped, counted below
    if len(pairs) < 5:
        raise CalibrationError(f"hand-eye calibration needs at least 5 views of the board, got {len(pairs)}")
    Tbg = [tf.inv(T) for T, _ in pairs]  # eye-to-hand: base -> gripper as OpenCV's "gripper2base"
    R_cb, t_cb = cv2.calibrateHandEye([T[:3, :3] for T in Tbg], [T[:3, 3] for T in Tbg],
                                      [p.T_cam_board[:3, :3] for _, p in pairs],
                                      [p.T_cam_board[:3, 3] for _, p in pairs], method=cv2.CALIB_HAND_EYE_TSAI)
    T_base_cam = tf.make(R_cb, np.ravel(t_cb))
    # consistency: the board's pose on the hand, from each view
    Thb = [tf.inv(T) @ T_base_cam @ p.T_cam_board for T, p in pairs]
    Tm = _mean_transform(Thb)
    dt = [1000 * np.linalg.norm(T[:3, 3] - Tm[:3, 3]) for T in Thb]
    dr = [np.rad2deg(tf.rotation_angle(Tm[:3, :3].T @ T[:3, :3])) for T in Thb]
    res = {"hand_eye_mm": float(np.sqrt(np.mean(np.square(dt)))),
           "hand_eye_deg": float(np.sqrt(np.mean(np.square(dr)))),
           "hand_eye_views": len(pairs), "hand_eye_views_rejected": len(list(images)) - len(pairs)
           if hasattr(images, "__len__") else 0}
    return T_base_cam, res


@dataclass
class Calibration:
    """Where the camera and the arm's base are in the table frame, when and how well measured."""

    T_table_camera: np.ndarray
    T_table_base: np.ndarray
    intrinsics: Intrinsics
    residuals: dict = field(default_factory=dict)
    date: str = ""
    source: str = ""  # "twin" or the camera's serial number / the lab's note

    def check(self, limits: CalibrationLimits = CalibrationLimits()) -> "Calibration":
        """This calibration if its residuals are within ``limits``; CalibrationError otherwise."""
        r = self.residuals
        bad = []
        for key, lim, unit in (("table_reprojection_px", limits.reprojection_px, "px"),
                               ("table_view_spread_mm", limits.table_view_spread_mm, "mm"),
                               ("hand_eye_mm", limits.hand_eye_mm, "mm"),
                               ("hand_eye_deg", limits.hand_eye_deg, "deg")):
            if key not in r:
                bad.append(f"{key} missing")
            elif not (np.isfinite(r[key]) and r[key] <= lim):
                bad.append(f"{key} = {r[key]:.3g} {unit} above the limit of {lim} {unit}")
        if bad:
            raise CalibrationError("calibration refused (recalibrate): " + "; ".join(bad))
        tf.check(self.T_table_camera, "T_table_camera")
        tf.check(self.T_table_base, "T_table_base")
        return self

    def to_dict(self) -> dict:
        return {"version": CALIBRATION_VERSION, "date": self.date, "source": self.source,
                "units": "metres; transforms map the second frame's coordinates into the first",
                "T_table_camera": np.round(self.T_table_camera, 9).tolist(),
                "T_table_base": np.round(self.T_table_base, 9).tolist(),
                "intrinsics": asdict(self.intrinsics), "residuals": self.residuals}

    def save(self, path: str | Path) -> Path:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(self.to_dict(), indent=1) + "\n")
        return path


def from_dict(d: dict) -> Calibration:
    if d.get("version") != CALIBRATION_VERSION:
        raise CalibrationError(f"calibration file version {d.get('version')!r}, expected {CALIBRATION_VERSION}")
    try:
        return Calibration(T_table_camera=np.array(d["T_table_camera"], float),
                           T_table_base=np.array(d["T_table_base"], float),
                           intrinsics=Intrinsics(**d["intrinsics"]), residuals=dict(d["residuals"]),
                           date=str(d.get("date", "")), source=str(d.get("source", "")))
    except (KeyError, TypeError) as exc:
        raise CalibrationError(f"calibration file is missing or has a bad field: {exc}") from exc


def load(path: str | Path, limits: CalibrationLimits = CalibrationLimits()) -> Calibration:
    """Read a saved calibration and refuse it if its residuals are above ``limits``."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no calibration at {path}: run the notebook's calibrate section first")
    try:
        d = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise CalibrationError(f"{path}: not a calibration file ({exc})") from exc
    return from_dict(d).check(limits)


def today() -> str:
    return _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")


# --------------------------------------------------------------------------- the procedure

TABLE_BOARD = BoardConfig()
"""The board laid on the table: 7 x 5 squares of 40 mm (28 x 20 cm)."""
HAND_BOARD = BoardConfig(squares=(5, 4), square_m=0.03, marker_m=0.022)
"""The board fixed to the back of the hand for the hand-eye step: 5 x 4 squares of 30 mm."""


def T_hand_board(cfg: BoardConfig = HAND_BOARD, standoff: float = 0.04) -> np.ndarray:
    """Where the twin mounts the hand board: face up, centred ``standoff`` above the palm centre.
    (The hand-eye solution does not need it; a real mount need not be measured.)"""
    lx, ly = cfg.size_m
    return tf.make(np.diag([1.0, -1.0, -1.0]), [-lx / 2, ly / 2, standoff])


def hand_eye_poses(n: int, T_table_base: np.ndarray, rng: np.random.Generator, center=(0.0, 0.0),
                   heights=(0.15, 0.30), max_yaw_deg: float = 60.0, max_tilt_deg: float = 30.0) -> list[np.ndarray]:
    """``n`` hand poses (base frame) above the table for the hand-eye step: palm down, the board
    facing the camera, turned and tilted so that the rotations are informative."""
    out = []
    for _ in range(n):
        yaw = np.deg2rad(rng.uniform(-max_yaw_deg, max_yaw_deg))
        ax, ay = np.deg2rad(rng.uniform(-max_tilt_deg, max_tilt_deg, 2))
        R = tf.euler_zyx_to_mat(yaw, ay, ax)
        p = [center[0] + rng.uniform(-0.06, 0.06), center[1] + rng.uniform(-0.06, 0.06), rng.uniform(*heights)]
        out.append(tf.inv(T_table_base) @ tf.make(R, p))
    return out


def calibrate_rig(arm, camera, poses, speed: float | None, guard, table_views: int = 3, log=None,
                  place_board=None, table_board: BoardConfig = TABLE_BOARD,
                  hand_board: BoardConfig = HAND_BOARD, source: str = "") -> Calibration:
    """The whole calibration on a rig (twin or real): table views, then the hand-eye poses.

    ``place_board(where)`` is called before each step with ``"table"`` (the board lies on the
    table) and ``"hand"`` (the board is fixed to the hand): the twin moves its board, a real run
    asks the operator. The arm moves, so ``guard`` (a :class:`.safety.SafetyGuard`) is required:
    the run must be confirmed and not a dry run, every pose is checked before the first motion,
    the speed is capped, and any error or interrupt stops the arm.
    """
    from .safety import SafetyError, stop_on_error

    log = log or (lambda *a, **k: None)
    if guard is None:
        raise SafetyError("calibrate_rig moves the arm: it needs a SafetyGuard")
    if not guard.may_move():  # SafetyError when unconfirmed
        raise SafetyError("calibrating moves the arm: not possible in a dry run (load a saved calibration)")
    speed = guard.check_speed(speed)
    for i, T in enumerate(poses):
        guard.check_pose(T, f"calibration pose {i}")
    if place_board:
        place_board("table")
    imgs, K = [], None
    for _ in range(table_views):
        img, K = camera.capture_color()
        imgs.append(img)
    T_table_cam, res = calibrate_table(imgs, K, table_board)
    log("calibrate_table", T_table_camera=T_table_cam, **res)
    if place_board:
        place_board("hand")
    T_bh, views = [], []
    with stop_on_error(arm, log=log):
        for T in poses:
            r = arm.move_to(T, speed, stop_force=guard.config.max_force)
            if r.stopped_by_force:
                raise SafetyError("unexpected contact while moving to a calibration pose")
            T_bh.append(arm.state().pose)
            views.append(camera.capture_color()[0])
    T_base_cam, res2 = hand_eye(T_bh, views, K, hand_board)
    res.update(res2)
    log("calibrate_hand_eye", T_base_camera=T_base_cam, **res2)
    return Calibration(T_table_camera=T_table_cam, T_table_base=T_table_cam @ tf.inv(T_base_cam), intrinsics=K,
                       residuals={k: (float(v) if isinstance(v, float) else v) for k, v in res.items()},
                       date=today(), source=source)
