"""From the real camera's depth image to the planner's view: the virtual overhead camera.

The planner was trained on the simulation's overhead camera (``scene.camera``: straight down
from 0.5 m above the table centre, 320 x 240 pixels, metric depth along its axis). A real
camera is rarely exactly there, so its depth image is

1. back-projected to 3-D with its intrinsics (pixels without depth, 0, are dropped) and moved
   into the table frame with the calibration's ``T_table_camera``;
2. checked against the table: a plane is fitted (RANSAC, then least squares on the inliers)
   to the points near z = 0, and every height is measured from that plane, which also absorbs
   a small tilt or offset left in the calibration;
3. cleaned (background removal): points below ``min_height`` above the plane (the table and
   its noise), above ``max_height``, or outside the planner's field of view are dropped, so
   the planner sees only the object on a perfectly flat table, as in simulation;
4. rendered into the virtual overhead camera with a z-buffer (each pixel keeps the highest
   point that falls in it); small holes inside the object (a sparser real image, stereo
   dropouts) are closed from their neighbours; every other pixel is the table.

A thin object below ``min_height`` (a card on a real table) disappears in step 3: the real
camera's noise sets the thinnest object the planner can see.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.ndimage import minimum_filter

from dyngrasp.sim.scene import CameraConfig
from . import transforms as tf
from .interfaces import DepthFrame


@dataclass(frozen=True)
class ReprojectionConfig:
    min_height: float = 0.0015  # m above the fitted table plane; lower is table
    noise_sigmas: float = 4.0  # ... or this many times the plane fit's residual, if larger
    max_height: float = 0.35  # m; higher is not an object on the table (the parked hand, a person)
    table_band: float = 0.02  # m: points this close to z = 0 are table candidates for the plane fit
    ransac_iterations: int = 200
    ransac_tolerance: float = 0.003  # m
    max_plane_tilt_deg: float = 5.0  # a fitted plane tilted more than this is refused (bad calibration)
    fill_iterations: int = 2  # hole closing passes
    seed: int = 0


class ReprojectionError(RuntimeError):
    """The table could not be found in the depth image (bad calibration or view)."""


@dataclass
class PlaneFit:
    normal: np.ndarray  # unit, pointing up
    offset: float  # plane: normal . p + offset = 0
    residual_m: float  # RMS distance of the inliers
    inliers: int
    tilt_deg: float


def table_points(frame: DepthFrame, T_table_camera: np.ndarray) -> np.ndarray:
    """The valid pixels of a depth frame as 3-D points (N, 3) in the table frame."""
    K = frame.intrinsics
    d = frame.depth
    v, u = np.nonzero(d > 0)
    z = d[v, u].astype(np.float64)
    if K.distorted:  # undistorted normalised coordinates (OpenCV's model)
        import cv2

        xy = cv2.undistortPoints(np.stack([u, v], 1).astype(np.float64)[:, None], K.matrix(),
                                 np.asarray(K.distortion)).reshape(-1, 2)
        pts = np.stack([xy[:, 0] * z, xy[:, 1] * z, z], axis=1)
    else:
        pts = np.stack([(u - K.cx) / K.fx * z, (v - K.cy) / K.fy * z, z], axis=1)
    return tf.apply(T_table_camera, pts)


def fit_table_plane(points: np.ndarray, cfg: ReprojectionConfig = ReprojectionConfig()) -> PlaneFit:
    """The table plane from points (N, 3) in the table frame (RANSAC then least squares)."""
    cand = points[np.abs(points[:, 2]) < cfg.table_band]
    if len(cand) < 100:
        raise ReprojectionError(f"only {len(cand)} depth points within {100 * cfg.table_band:.0f} cm of the "
                                "calibrated table plane: is the calibration right, the table in view?")
    rng = np.random.default_rng(cfg.seed)
    sub = cand[rng.choice(len(cand), min(len(cand), 20000), replace=False)]
    best, best_n = None, -1
    for _ in range(cfg.ransac_iterations):
        a, b, c = sub[rng.choice(len(sub), 3, replace=False)]
        n = np.cross(b - a, c - a)
        nn = np.linalg.norm(n)
        if nn < 1e-9:
            continue
        n /= nn
        k = int(np.sum(np.abs((sub - a) @ n) < cfg.ransac_tolerance))
        if k > best_n:
            best, best_n = (n, a), k
    n, a = best
    inl = cand[np.abs((cand - a) @ n) < cfg.ransac_tolerance]
    c = inl.mean(axis=0)
    _, _, Vt = np.linalg.svd(inl - c, full_matrices=False)
    n = Vt[2] if Vt[2][2] > 0 else -Vt[2]
    off = -float(n @ c)
    res = float(np.sqrt(np.mean((inl @ n + off) ** 2)))
    tilt = float(np.rad2deg(np.arccos(np.clip(n[2], -1, 1))))
    if tilt > cfg.max_plane_tilt_deg:
        raise ReprojectionError(f"the fitted table plane is tilted {tilt:.1f} deg from the calibrated one "
                                f"(limit {cfg.max_plane_tilt_deg}): recalibrate")
    return PlaneFit(n, off, res, len(inl), tilt)


@dataclass
class OverheadView:
    depth: np.ndarray  # (camera.height_px, camera.width) metric depth of the virtual overhead camera
    plane: PlaneFit
    n_object_points: int
    min_height_m: float


def overhead_depth(frame: DepthFrame, T_table_camera: np.ndarray, camera: CameraConfig,
                   cfg: ReprojectionConfig = ReprojectionConfig()) -> OverheadView:
    """The planner's native depth image, seen by the virtual overhead camera (module docstring)."""
    pts = table_points(frame, T_table_camera)
    plane = fit_table_plane(pts, cfg)
    h = pts @ plane.normal + plane.offset
    # project onto the plane: xy in the plane's own frame (a tiny tilt moves xy by h sin(tilt))
    xy = pts[:, :2] - np.outer(h, plane.normal[:2])
    thr = max(cfg.min_height, cfg.noise_sigmas * plane.residual_m)
    H, W, f, zc = camera.height_px, camera.width, camera.focal_px, camera.height
    keep = (h > thr) & (h < min(cfg.max_height, zc - 0.02))
    xy, h = xy[keep], h[keep]
    depth_pt = zc - h
    col = np.floor(xy[:, 0] * f / depth_pt + W / 2).astype(np.int64)
    row = np.floor(H / 2 - xy[:, 1] * f / depth_pt).astype(np.int64)
    inside = (col >= 0) & (col < W) & (row >= 0) & (row < H)
    zbuf = np.full(H * W, np.inf)
    np.minimum.at(zbuf, row[inside] * W + col[inside], depth_pt[inside])
    zbuf = zbuf.reshape(H, W)
    for _ in range(cfg.fill_iterations):  # close holes: an empty pixel with >= 4 object neighbours
        obj = np.isfinite(zbuf)
        p = np.pad(obj, 1)  # no wrap-around at the image's edges
        nb = sum(p[1 + dy:H + 1 + dy, 1 + dx:W + 1 + dx] for dy in (-1, 0, 1) for dx in (-1, 0, 1)
                 if (dy, dx) != (0, 0))
        fill = ~obj & (nb >= 4)
        if not fill.any():
            break
        zbuf[fill] = minimum_filter(zbuf, 3)[fill]
    out = np.where(np.isfinite(zbuf), zbuf, zc).astype(np.float32)
    return OverheadView(out, plane, int(inside.sum()), float(thr))
