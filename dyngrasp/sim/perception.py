"""Depth images and what is estimated from them alone: the object's centroid and yaw phi0.

The depth image is metric depth [m] along the optical axis of the overhead
camera, rendered at the native resolution (320 x 240) and pooled 10x10 to the
paper's 32 x 24. Pooling keeps the **minimum depth** of each block (the maximum
height above the table): a block that contains any part of the object shows the
object, so thin objects and edges survive pooling instead of being eroded into
the table, which is what the paper's "max pooling to retain the object's edge
information" achieves (their max-pooling is over height, i.e. min over depth).
"""
from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from dyngrasp.sim.objects import min_area_rectangle
from dyngrasp.sim.scene import CameraConfig, Scene

POOLED_SHAPE = (24, 32)  # rows (H), columns (W)
SEGMENT_THRESHOLD_M = 0.0008  # a pixel belongs to the object if it is this much above the table
PCA_ANISOTROPY = 1.3  # eigenvalue ratio above which the footprint's principal axis gives phi0


class DepthCamera:
    """Metric depth images of a scene's ``overhead`` camera, without a display.

    Two backends give the same pinhole image (same pixel centres, depth along the optical
    axis): ``"raycast"`` (default) casts one ray per pixel with ``mujoco.mj_multiRay`` against
    the table (group 0) and the object's visual mesh (group 2): exact geometry, no GL context,
    about 15 ms per image, and cheap to create for every new scene; ``"gl"`` renders with
    ``mujoco.Renderer`` (EGL or OSMesa; about 5 ms per image but ~0.2 s to create a context per
    model). The tests check that the two agree.

    Use as a context manager or call :meth:`close` (a GL context is not garbage collected).
    """

    def __init__(self, scene: Scene, backend: str = "raycast"):
        if backend not in ("raycast", "gl"):
            raise ValueError(f"unknown depth backend {backend!r} (raycast or gl)")
        cam = scene.config.camera
        self.scene = scene
        self.camera = cam
        self.backend = backend
        self._renderer = None
        if backend == "gl":
            self._renderer = mujoco.Renderer(scene.model, height=cam.height_px, width=cam.width)
            self._renderer.enable_depth_rendering()
            self._opt = mujoco.MjvOption()
            self._opt.geomgroup[:] = 0
            self._opt.geomgroup[0] = 1  # table
            self._opt.geomgroup[2] = 1  # visual meshes (object; the hand is out of view)
        else:
            rx, ry = pixel_rays(cam)
            vec = np.stack([rx, ry, -np.ones_like(rx)], axis=-1).reshape(-1, 3)
            self._vec = np.ascontiguousarray(vec, dtype=np.float64)
            self._n = len(vec)
            self._groups = np.array([1, 0, 1, 0, 0, 0], np.uint8)
            self._geomid = np.zeros(self._n, np.int32)
            self._dist = np.zeros(self._n, np.float64)

    def render(self, data: mujoco.MjData) -> np.ndarray:
        """Native-resolution metric depth image (H, W) [m], row 0 = +y (far side)."""
        cam = self.camera
        if self.backend == "gl":
            self._renderer.update_scene(data, camera="overhead", scene_option=self._opt)
            return np.array(self._renderer.render(), dtype=np.float32)
        pos = data.cam("overhead").xpos.astype(np.float64)
        R = data.cam("overhead").xmat.reshape(3, 3)
        vec = np.ascontiguousarray(self._vec @ R.T)
        mujoco.mj_multiRay(self.scene.model, data, pos, vec.ravel(), self._groups, 1, -1,
                           self._geomid, self._dist, None, self._n, 10.0)
        dist = np.where(self._geomid >= 0, self._dist, 10.0)
        # the ray direction has unit optical-axis component, so the distance along the ray
        # (in units of the direction vector) is the depth along the optical axis
        return dist.reshape(cam.height_px, cam.width).astype(np.float32)

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def pool_depth(depth: np.ndarray, shape: tuple[int, int] = POOLED_SHAPE) -> np.ndarray:
    """Min-pool a depth image (H, W) to ``shape`` (keeps the nearest surface of each block)."""
    H, W = depth.shape
    h, w = shape
    if H % h or W % w:
        raise ValueError(f"depth image {depth.shape} is not an integer multiple of {shape}")
    return depth.reshape(h, H // h, w, W // w).min(axis=(1, 3))


def pixel_rays(cam: CameraConfig) -> tuple[np.ndarray, np.ndarray]:
    """Per-pixel (x/z, y/z) of the pinhole model in the camera frame (x right, y up)."""
    f = cam.focal_px
    cols = (np.arange(cam.width) + 0.5 - cam.width / 2) / f
    rows = (cam.height_px / 2 - np.arange(cam.height_px) - 0.5) / f
    return np.meshgrid(cols, rows)


def backproject(depth: np.ndarray, cam: CameraConfig) -> np.ndarray:
    """World coordinates (H, W, 3) of every pixel of a native depth image."""
    rx, ry = pixel_rays(cam)
    pts = np.empty(depth.shape + (3,))
    pts[..., 0] = rx * depth
    pts[..., 1] = ry * depth
    pts[..., 2] = cam.height - depth
    return pts


@dataclass
class PoseEstimate:
    centroid: np.ndarray  # world frame [m]
    phi0: float  # yaw of the footprint's long axis, in [-pi/2, pi/2) [rad]
    length: float  # footprint long side [m]
    width: float  # footprint short side [m]
    height: float  # highest point above the table [m]
    n_pixels: int


class PerceptionError(RuntimeError):
    """Nothing (or too little) of an object is visible in the depth image."""


def estimate_pose(depth: np.ndarray, cam: CameraConfig, min_pixels: int = 12) -> PoseEstimate:
    """Centroid and rotation phi0 of the object from a native depth image alone.

    Pixels more than :data:`SEGMENT_THRESHOLD_M` above the table plane are the
    object. Each is back-projected to 3-D; the centroid's x, y is the mean of
    those points weighted by the table area each pixel covers (depth^2), which
    makes it the centroid of the visible surface's top-down projection, and its z
    is half the object's height (exact for shapes symmetric about their mid
    height: boxes, cylinders, spheres, lying capsules). phi0 is the direction of
    the footprint's principal axis when the footprint is elongated (second-moment
    eigenvalue ratio above :data:`PCA_ANISOTROPY`), else the long side of its
    minimum-area rectangle (squares, triangles).
    """
    pts = backproject(depth, cam)
    height = pts[..., 2]
    mask = height > SEGMENT_THRESHOLD_M
    n = int(mask.sum())
    if n < min_pixels:
        raise PerceptionError(f"only {n} object pixels in the depth image (need {min_pixels})")
    p = pts[mask]
    w = depth[mask].astype(float) ** 2
    xy = (p[:, :2] * w[:, None]).sum(0) / w.sum()
    top = float(height[mask].max())
    phi0, length, width = min_area_rectangle(p[:, :2])
    # an elongated footprint: the principal axis of its area moments is the more robust
    # direction estimate (it uses every pixel, not only the boundary); a square, round or
    # triangular footprint has no principal axis, so the rectangle's side is kept
    d = p[:, :2] - xy
    cov = (d * w[:, None]).T @ d / w.sum()
    evals, evecs = np.linalg.eigh(cov)
    if evals[1] > PCA_ANISOTROPY * evals[0]:
        major = evecs[:, 1]
        phi0 = float((np.arctan2(major[1], major[0]) + np.pi / 2) % np.pi - np.pi / 2)
    return PoseEstimate(centroid=np.array([xy[0], xy[1], top / 2]), phi0=phi0, length=length,
                        width=width, height=top, n_pixels=n)


def angle_error(estimate: float, truth: float, period: float) -> float:
    """Smallest |estimate - truth| modulo ``period`` [rad]."""
    d = (estimate - truth) % period
    return float(min(d, period - d))


# --------------------------------------------------------------------------- canonical images

CANONICAL_CELL_M = 0.002
"""Cell size of the stored canonical height map [m]; the networks' views pool it by 1, 2 or 3."""
CANONICAL_SHAPE = (72, 96)
"""Rows x columns of the stored canonical height map: 14.4 x 19.2 cm at 2 mm."""
VIEW_CELLS_M = (0.002, 0.004, 0.006)
"""Cell sizes of the 32 x 24 network views of the canonical map: the central 6.4 x 4.8 cm at
2 mm, 12.8 x 9.6 cm at 4 mm, or all of it, 19.2 x 14.4 cm, at 6 mm per pixel."""


def rotate_xy(xy, phi0: float) -> np.ndarray:
    """World-axis offsets (..., 2) expressed in the canonical frame (x along ``phi0``)."""
    xy = np.asarray(xy, float)
    c, s = np.cos(phi0), np.sin(phi0)
    return np.stack([c * xy[..., 0] + s * xy[..., 1], -s * xy[..., 0] + c * xy[..., 1]], axis=-1)


def canonical_heightmap(depth: np.ndarray, cam: CameraConfig, center_xy, phi0: float,
                        cell_m: float = CANONICAL_CELL_M, shape: tuple[int, int] = CANONICAL_SHAPE) -> np.ndarray:
    """The object's height above the table [m] on a grid in the *canonical frame* (H, W) float32.

    The canonical frame is centred on ``center_xy`` (the perceived centroid) with its x axis
    along ``phi0`` (the footprint's long axis); columns run along +x, row 0 is the +y side.
    Every object pixel of the native depth image (more than :data:`SEGMENT_THRESHOLD_M` above
    the table) is back-projected to 3-D, expressed in that frame and binned orthographically;
    a cell keeps the highest point that falls in it (the max-over-height pooling of
    :func:`pool_depth`), table cells are 0. A scene shifted and rotated on the table gives the
    same map (up to pixel sampling and the perspective's self-occlusion): the networks no
    longer have to learn where the object lies nor how it is turned.
    """
    H, W = shape
    pts = backproject(depth, cam)
    h = pts[..., 2]
    mask = h > SEGMENT_THRESHOLD_M
    out = np.zeros(H * W, np.float64)
    if mask.any():
        uv = rotate_xy(pts[mask][:, :2] - np.asarray(center_xy, float)[:2], phi0)
        col = np.floor(uv[:, 0] / cell_m + W / 2).astype(np.int64)
        row = np.floor(H / 2 - uv[:, 1] / cell_m).astype(np.int64)
        inside = (col >= 0) & (col < W) & (row >= 0) & (row < H)
        np.maximum.at(out, row[inside] * W + col[inside], h[mask][inside])
    return out.reshape(H, W).astype(np.float32)


def canonical_view(hmap: np.ndarray, cell_m: float) -> np.ndarray:
    """The networks' 32 x 24 view of canonical height maps (..., 72, 96) at ``cell_m`` per pixel.

    ``cell_m`` is one of :data:`VIEW_CELLS_M`: the map's central (24 k) x (32 k) cells max-pooled
    k x k, k = cell_m / 2 mm.
    """
    k = int(round(cell_m / CANONICAL_CELL_M))
    if k < 1 or not np.isclose(k * CANONICAL_CELL_M, cell_m) or 24 * k > CANONICAL_SHAPE[0]:
        raise ValueError(f"view cell {cell_m} m is not one of {VIEW_CELLS_M}")
    hmap = np.asarray(hmap, np.float32)
    if hmap.shape[-2:] != CANONICAL_SHAPE:
        raise ValueError(f"canonical height maps must have shape {CANONICAL_SHAPE}, got {hmap.shape}")
    h, w = POOLED_SHAPE[0] * k, POOLED_SHAPE[1] * k
    r0, c0 = (CANONICAL_SHAPE[0] - h) // 2, (CANONICAL_SHAPE[1] - w) // 2
    crop = hmap[..., r0:r0 + h, c0:c0 + w]
    lead = crop.shape[:-2]
    return crop.reshape(*lead, POOLED_SHAPE[0], k, POOLED_SHAPE[1], k).max(axis=(-3, -1))
