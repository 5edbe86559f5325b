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

import hashlib
from collections import OrderedDict
from dataclasses import dataclass
from functools import lru_cache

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
    the table (group 0) and the visual meshes (group 2): exact geometry, no GL context, and
    cheap to create for every new scene; ``"gl"`` renders with
    ``mujoco.Renderer`` (EGL or OSMesa; about 5 ms per image but ~0.2 s to create a context per
    model). The tests check that the two agree.

    A ray costs about the same whatever it hits (0.25 us, mostly MuJoCo's per-geom tests), so
    the ray caster casts a full image only of what does not move between scenes: everything but
    the ``object`` body, once per camera pose and pose of the other geoms (:func:`background`,
    kept for the process). Of a scene it casts only the rays that can reach the object: the
    pixels whose rays pass within the bounding spheres of the object's geoms
    (:func:`object_window`). A ray outside that window cannot hit the object, and MuJoCo
    computes each ray on its own, so the image is the same, bit for bit, as a cast of every
    pixel (``window=False``; tests/test_perception.py checks it).

    Use as a context manager or call :meth:`close` (a GL context is not garbage collected).
    """

    def __init__(self, scene: Scene, backend: str = "raycast", window: bool = True):
        if backend not in ("raycast", "gl"):
            raise ValueError(f"unknown depth backend {backend!r} (raycast or gl)")
        cam = scene.config.camera
        self.scene = scene
        self.camera = cam
        self.backend = backend
        self.window = window
        self._renderer = None
        if backend == "gl":
            self._renderer = mujoco.Renderer(scene.model, height=cam.height_px, width=cam.width)
            self._renderer.enable_depth_rendering()
            self._opt = mujoco.MjvOption()
            self._opt.geomgroup[:] = 0
            self._opt.geomgroup[0] = 1  # table
            self._opt.geomgroup[2] = 1  # visual meshes (object; the hand is out of view)
        else:
            self._vec = ray_directions(cam)
            self._n = len(self._vec)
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
        m = self.scene.model
        obj = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "object")
        win = object_window(m, data, obj, pos, R, cam, self._groups) if (self.window and obj >= 0) else None
        if win is None:
            mujoco.mj_multiRay(m, data, pos, vec.ravel(), self._groups, 1, -1,
                               self._geomid, self._dist, None, self._n, 10.0)
            geomid, dist = self._geomid, self._dist
        else:
            geomid, dist = background(m, data, obj, pos, vec, self._groups)
            geomid, dist = geomid.copy(), dist.copy()
            r0, r1, c0, c1 = win
            idx = (np.arange(r0, r1)[:, None] * cam.width + np.arange(c0, c1)[None, :]).ravel()
            n = len(idx)
            if n:
                sub_id = np.zeros(n, np.int32)
                sub_dist = np.zeros(n, np.float64)
                mujoco.mj_multiRay(m, data, pos, np.ascontiguousarray(vec[idx]).ravel(), self._groups, 1, -1,
                                   sub_id, sub_dist, None, n, 10.0)
                geomid[idx], dist[idx] = sub_id, sub_dist
        dist = np.where(geomid >= 0, dist, 10.0)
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


def object_window(model, data, body: int, pos: np.ndarray, R: np.ndarray, cam: CameraConfig,
                  groups: np.ndarray) -> tuple[int, int, int, int] | None:
    """The pixel rectangle ``(row0, row1, col0, col1)`` (ends exclusive) outside which no ray of
    the pinhole camera at ``pos`` (orientation ``R``, looking along its -z) meets ``body``'s
    geoms in ``groups``: the projections of a mesh's vertices (a ray that meets a triangle
    passes inside its vertices' projections) or of a geom's bounding sphere, one pixel wider on
    every side; ``None`` where it cannot be bounded (a geom reaches behind the camera, or has no
    finite bound)."""
    geoms = [g for g in range(model.ngeom) if model.geom_bodyid[g] == body
             and 0 <= model.geom_group[g] < len(groups) and groups[model.geom_group[g]]]
    if not geoms:
        return 0, 0, 0, 0
    f = cam.focal_px
    lo = np.array([np.inf, np.inf])
    hi = -lo
    for g in geoms:
        if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH:
            mid = model.geom_dataid[g]
            a, n = model.mesh_vertadr[mid], model.mesh_vertnum[mid]
            world = data.geom_xpos[g] + model.mesh_vert[a:a + n].astype(np.float64) @ data.geom_xmat[g].reshape(3, 3).T
            c = (world - pos) @ R  # camera frame
            depth = -c[:, 2]
            if not depth.min() > 1e-6:
                return None
            ratios = c[:, :2] / depth[:, None]
            lo, hi = np.minimum(lo, ratios.min(axis=0)), np.maximum(hi, ratios.max(axis=0))
            continue
        r = float(model.geom_rbound[g])
        if not r > 0:
            return None
        c = R.T @ (data.geom_xpos[g] - pos)
        d = -c[2]  # depth of the centre along the optical axis
        if d - r <= 1e-6:
            return None
        for k in (0, 1):  # x / depth and y / depth over the sphere's bounding box
            ratios = [(c[k] + s * r) / (d + t * r) for s in (-1, 1) for t in (-1, 1)]
            lo[k], hi[k] = min(lo[k], min(ratios)), max(hi[k], max(ratios))
    # pixel (row, col) has ray (x/z, y/z) = ((col + 0.5 - W/2) / f, (H/2 - row - 0.5) / f)
    c0 = int(np.floor(lo[0] * f + cam.width / 2 - 0.5)) - 1
    c1 = int(np.ceil(hi[0] * f + cam.width / 2 - 0.5)) + 2
    r0 = int(np.floor(cam.height_px / 2 - 0.5 - hi[1] * f)) - 1
    r1 = int(np.ceil(cam.height_px / 2 - 0.5 - lo[1] * f)) + 2
    r0, r1 = min(max(r0, 0), cam.height_px), min(max(r1, 0), cam.height_px)
    c0, c1 = min(max(c0, 0), cam.width), min(max(c1, 0), cam.width)
    return r0, max(r0, r1), c0, max(c0, c1)


BACKGROUND_CACHE = 8  # background images kept per process (0.9 MB each)
_backgrounds: OrderedDict = OrderedDict()


def _background_key(model, data, body: int, pos: np.ndarray, vec: np.ndarray, groups: np.ndarray) -> bytes:
    """What a cast with ``body`` excluded depends on: the rays (their origin, the first, middle
    and last directions and their number: the pinhole grid is regular) and every other geom in
    ``groups`` (its pose, type, size and mesh)."""
    sel = np.array([model.geom_bodyid[g] != body and 0 <= model.geom_group[g] < len(groups)
                    and bool(groups[model.geom_group[g]]) for g in range(model.ngeom)], bool)
    h = hashlib.blake2b(digest_size=20)
    rays = vec[[0, len(vec) // 2, -1]] if len(vec) else vec
    for a in (pos, rays, np.array([len(vec)]), groups, data.geom_xpos[sel], data.geom_xmat[sel], model.geom_type[sel],
              model.geom_size[sel], model.geom_dataid[sel]):
        h.update(np.ascontiguousarray(a).tobytes())
    for g in np.flatnonzero(sel):
        if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH:
            mid = model.geom_dataid[g]
            a, n = model.mesh_vertadr[mid], model.mesh_vertnum[mid]
            h.update(model.mesh_vert[a:a + n].tobytes())
            a, n = model.mesh_faceadr[mid], model.mesh_facenum[mid]
            h.update(model.mesh_face[a:a + n].tobytes())
    return h.digest()


def background(model, data, body: int, pos: np.ndarray, vec: np.ndarray, groups: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray]:
    """``(geomid, dist)`` of every ray ``vec`` from ``pos`` with ``body`` left out, from the
    process's cache when nothing it depends on has changed (do not modify the arrays)."""
    key = _background_key(model, data, body, pos, vec, groups)
    hit = _backgrounds.get(key)
    if hit is not None:
        _backgrounds.move_to_end(key)
        return hit
    n = len(vec)
    geomid, dist = np.zeros(n, np.int32), np.zeros(n, np.float64)
    mujoco.mj_multiRay(model, data, pos, np.ascontiguousarray(vec).ravel(), groups, 1, body,
                       geomid, dist, None, n, 10.0)
    _backgrounds[key] = (geomid, dist)
    while len(_backgrounds) > BACKGROUND_CACHE:
        _backgrounds.popitem(last=False)
    return geomid, dist


def pool_depth(depth: np.ndarray, shape: tuple[int, int] = POOLED_SHAPE) -> np.ndarray:
    """Min-pool a depth image (H, W) to ``shape`` (keeps the nearest surface of each block)."""
    H, W = depth.shape
    h, w = shape
    if H % h or W % w:
        raise ValueError(f"depth image {depth.shape} is not an integer multiple of {shape}")
    return min_pool(depth, H // h, W // w)


def min_pool(a: np.ndarray, k_rows: int, k_cols: int) -> np.ndarray:
    """The minimum of each ``k_rows`` x ``k_cols`` block of the last two axes (their sizes are
    multiples of the block). Equal to ``a.reshape(.., h, k_rows, w, k_cols).min(axis=(-3, -1))``
    (a minimum is exact), by elementwise minima of strided slices, which is many times faster
    than numpy's strided reduction."""
    H, W = a.shape[-2:]
    if H % k_rows or W % k_cols:
        raise ValueError(f"array of shape {a.shape} is not a multiple of the block {k_rows} x {k_cols}")
    r = a[..., 0:H:k_rows, :]
    for i in range(1, k_rows):
        r = np.minimum(r, a[..., i:H:k_rows, :])
    out = r[..., 0:W:k_cols]
    for j in range(1, k_cols):
        out = np.minimum(out, r[..., j:W:k_cols])
    return out


@lru_cache(maxsize=8)
def pixel_rays(cam: CameraConfig) -> tuple[np.ndarray, np.ndarray]:
    """Per-pixel (x/z, y/z) of the pinhole model in the camera frame (x right, y up); computed
    once per camera (the arrays are read-only)."""
    f = cam.focal_px
    cols = (np.arange(cam.width) + 0.5 - cam.width / 2) / f
    rows = (cam.height_px / 2 - np.arange(cam.height_px) - 0.5) / f
    rx, ry = np.meshgrid(cols, rows)
    rx.flags.writeable = False
    ry.flags.writeable = False
    return rx, ry


@lru_cache(maxsize=8)
def ray_directions(cam: CameraConfig) -> np.ndarray:
    """Per-pixel ray directions (H * W, 3) in the camera frame, row-major, with unit optical-axis
    component ``(x/z, y/z, -1)``; computed once per camera (read-only)."""
    rx, ry = pixel_rays(cam)
    vec = np.ascontiguousarray(np.stack([rx, ry, -np.ones_like(rx)], axis=-1).reshape(-1, 3), dtype=np.float64)
    vec.flags.writeable = False
    return vec


def backproject(depth: np.ndarray, cam: CameraConfig) -> np.ndarray:
    """World coordinates (H, W, 3) of every pixel of a native depth image."""
    rx, ry = pixel_rays(cam)
    pts = np.empty(depth.shape + (3,))
    pts[..., 0] = rx * depth
    pts[..., 1] = ry * depth
    pts[..., 2] = cam.height - depth
    return pts


@dataclass(frozen=True)
class ObjectPixels:
    """The object pixels of a native depth image (more than :data:`SEGMENT_THRESHOLD_M` above
    the table), in row-major pixel order."""

    points: np.ndarray  # (n, 3) world coordinates: the rows of backproject(depth, cam)[mask]
    depth: np.ndarray  # (n,) their depth [m], as rendered


def object_pixels(depth: np.ndarray, cam: CameraConfig) -> ObjectPixels:
    """The :class:`ObjectPixels` of ``depth``, back-projected for those pixels only."""
    rx, ry = pixel_rays(cam)
    height = np.asarray(cam.height - depth, np.float64)
    mask = height > SEGMENT_THRESHOLD_M
    d = depth[mask]
    return ObjectPixels(np.column_stack([rx[mask] * d, ry[mask] * d, height[mask]]), d)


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


def estimate_pose(depth: np.ndarray, cam: CameraConfig, min_pixels: int = 12,
                  pixels: ObjectPixels | None = None) -> PoseEstimate:
    """Centroid and rotation phi0 of the object from a native depth image alone.

    Pixels more than :data:`SEGMENT_THRESHOLD_M` above the table plane are the
    object. Each is back-projected to 3-D; the centroid's x, y is the mean of
    those points weighted by the table area each pixel covers (depth^2), which
    makes it the centroid of the visible surface's top-down projection, and its z
    is half the object's height (exact for shapes symmetric about their mid
    height: boxes, cylinders, spheres, lying capsules). phi0 is the direction of
    the footprint's principal axis when the footprint is elongated (second-moment
    eigenvalue ratio above :data:`PCA_ANISOTROPY`), else the long side of its
    minimum-area rectangle (squares, triangles). ``pixels``: the image's
    :func:`object_pixels` where the caller has them already.
    """
    px = object_pixels(depth, cam) if pixels is None else pixels
    p = px.points
    n = len(p)
    if n < min_pixels:
        raise PerceptionError(f"only {n} object pixels in the depth image (need {min_pixels})")
    w = px.depth.astype(float) ** 2
    xy = (p[:, :2] * w[:, None]).sum(0) / w.sum()
    top = float(p[:, 2].max())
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
                        cell_m: float = CANONICAL_CELL_M, shape: tuple[int, int] = CANONICAL_SHAPE,
                        pixels: ObjectPixels | None = None) -> np.ndarray:
    """The object's height above the table [m] on a grid in the *canonical frame* (H, W) float32.

    The canonical frame is centred on ``center_xy`` (the perceived centroid) with its x axis
    along ``phi0`` (the footprint's long axis); columns run along +x, row 0 is the +y side.
    Every object pixel of the native depth image (more than :data:`SEGMENT_THRESHOLD_M` above
    the table) is back-projected to 3-D, expressed in that frame and binned orthographically;
    a cell keeps the highest point that falls in it (the max-over-height pooling of
    :func:`pool_depth`), table cells are 0. A scene shifted and rotated on the table gives the
    same map (up to pixel sampling and the perspective's self-occlusion): the networks no
    longer have to learn where the object lies nor how it is turned. ``pixels``: the image's
    :func:`object_pixels` where the caller has them already.
    """
    H, W = shape
    p = (object_pixels(depth, cam) if pixels is None else pixels).points
    out = np.zeros(H * W, np.float64)
    if len(p):
        uv = rotate_xy(p[:, :2] - np.asarray(center_xy, float)[:2], phi0)
        col = np.floor(uv[:, 0] / cell_m + W / 2).astype(np.int64)
        row = np.floor(H / 2 - uv[:, 1] / cell_m).astype(np.int64)
        inside = (col >= 0) & (col < W) & (row >= 0) & (row < H)
        np.maximum.at(out, row[inside] * W + col[inside], p[:, 2][inside])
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
