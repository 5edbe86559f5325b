"""Graspable objects: the seven training shape types and arbitrary mesh files.

Every object is an :class:`ObjectModel`: a surface mesh (for depth images,
surface sampling and Q1), a list of collision geoms (MuJoCo primitives where the
shape is one, convex hulls otherwise), mass properties, and a *resting pose*:
the geometry is stored already rotated into a stable pose on a table whose top
is the plane z = 0, with the footprint centre at the origin. Placing the object
on the table is then a translation in x, y and a yaw about z.

Units: metres, kilograms, radians throughout.
"""
from __future__ import annotations

import functools
import hashlib
import inspect
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import trimesh

from dyngrasp.infra.io import atomic_path
from dyngrasp.infra.paths import CACHE_DIR, YCB_DIR
from dyngrasp.sim.geometry import mat_to_quat_trimesh, quat_to_mat_trimesh, rotation_between

TRAINING_TYPES: tuple[str, ...] = ("box", "cylinder", "sphere", "prism", "card", "capsule", "ellipsoid")
"""The seven basic training shape types (paper Figure 4A)."""

MIN_EXTENT_M = 0.003
"""Smallest accepted largest-extent of an object (3 mm); below it is surely a unit error."""
MAX_EXTENT_M = 0.6
"""Largest accepted extent of an object (60 cm): far bigger than the hand can hold."""
MIN_THICKNESS_M = 0.0005


class MeshError(ValueError):
    """A mesh file that cannot be used as an object (names the file and the problem)."""


@dataclass
class CollisionGeom:
    """One collision geom in the object's resting frame.

    ``kind`` is a MuJoCo geom type name (``box``, ``cylinder``, ``sphere``,
    ``capsule``, ``ellipsoid``) with MuJoCo ``size``, or ``mesh`` with convex
    ``vertices`` (n, 3) and ``faces`` (m, 3).
    """

    kind: str
    pos: np.ndarray = field(default_factory=lambda: np.zeros(3))
    quat: np.ndarray = field(default_factory=lambda: np.array([1.0, 0, 0, 0]))
    size: np.ndarray | None = None
    vertices: np.ndarray | None = None
    faces: np.ndarray | None = None


@dataclass
class ObjectModel:
    """An object in its resting pose on a table top at z = 0 (footprint centre at x = y = 0)."""

    name: str
    kind: str  # one of TRAINING_TYPES, or "mesh"
    mesh: trimesh.Trimesh  # surface, resting frame
    geoms: list[CollisionGeom]
    mass: float  # kg
    com: np.ndarray  # centre of mass, resting frame [m]
    inertia: np.ndarray  # 3x3 inertia tensor about the COM, resting frame axes [kg m^2]
    params: dict = field(default_factory=dict)  # generator parameters (sizes in m)
    yaw_symmetry: float | None = None  # footprint symmetry period [rad]; None: rotationally symmetric
    long_axis_yaw: float = 0.0  # yaw of the footprint's long axis in the resting frame [rad]

    @property
    def extents(self) -> np.ndarray:
        """Axis-aligned size of the resting object [m]."""
        return self.mesh.extents.copy()

    @property
    def height(self) -> float:
        return float(self.mesh.bounds[1, 2])


# --------------------------------------------------------------------------- geometry helpers

def min_area_rectangle(points_xy: np.ndarray) -> tuple[float, float, float]:
    """Minimum-area bounding rectangle of 2-D points: ``(long_axis_angle, length, width)``.

    The angle is that of the rectangle's long side, in (-pi/2, pi/2].
    Rotating calipers over the convex hull edges.
    """
    from scipy.spatial import ConvexHull, QhullError

    pts = np.asarray(points_xy, dtype=float)
    try:
        hull = pts[ConvexHull(pts).vertices]
    except (QhullError, ValueError):
        hull = pts
    edges = np.diff(np.vstack([hull, hull[:1]]), axis=0)
    angles = np.unique(np.mod(np.arctan2(edges[:, 1], edges[:, 0]), np.pi / 2))
    best = None
    for a in angles:
        c, s = np.cos(a), np.sin(a)
        u = hull @ np.array([c, s])
        v = hull @ np.array([-s, c])
        du, dv = u.max() - u.min(), v.max() - v.min()
        area = du * dv
        if best is None or area < best[0] - 1e-15:
            best = (area, a, du, dv)
    _, a, du, dv = best
    if dv > du:
        a, du, dv = a + np.pi / 2, dv, du
    a = (a + np.pi / 2) % np.pi - np.pi / 2  # to [-pi/2, pi/2)
    return float(a), float(du), float(dv)


def _mass_properties(mesh: trimesh.Trimesh, mass: float) -> tuple[np.ndarray, np.ndarray]:
    """COM and inertia about the COM of a solid mesh scaled to ``mass``."""
    m = mesh if mesh.is_volume else mesh.convex_hull
    vol = float(m.volume)
    if not vol > 0:
        raise ValueError("mesh has no volume")
    m = m.copy()
    m.density = mass / vol
    return np.asarray(m.center_mass, float), np.asarray(m.moment_inertia, float)


def finish_object(name, kind, mesh, geoms, mass, params, symmetric_footprint=False, rest=np.eye(4),
                  com=None, inertia=None) -> ObjectModel:
    """An object model from a mesh, its collision geoms and mass: apply the resting transform,
    centre the footprint, fill footprint orientation data."""
    mesh = mesh.copy()
    mesh.apply_transform(rest)
    geoms = [_transform_geom(g, rest) for g in geoms]
    if com is not None:
        com = (rest[:3, :3] @ com) + rest[:3, 3]
        inertia = rest[:3, :3] @ inertia @ rest[:3, :3].T
    lo, hi = mesh.bounds
    # the lowest point of the collision geometry touches the table: it is what rests on it
    # (the CoACD hulls of a scanned mesh can differ from its surface by millimetres)
    hull_lo = [g.vertices[:, 2].min() for g in geoms if g.kind == "mesh"]
    z_lo = min(hull_lo) if hull_lo else lo[2]
    shift = np.array([-(lo[0] + hi[0]) / 2, -(lo[1] + hi[1]) / 2, -z_lo])
    T = np.eye(4)
    T[:3, 3] = shift
    mesh.apply_transform(T)
    geoms = [_transform_geom(g, T) for g in geoms]
    if com is None:
        com, inertia = _mass_properties(mesh, mass)
    else:
        com = com + shift
    angle, length, width = min_area_rectangle(mesh.vertices[:, :2])
    if symmetric_footprint:
        sym = None
    elif width > 0 and length / width >= 1.15:
        sym = np.pi
    else:
        sym = np.pi / 2
    return ObjectModel(name=name, kind=kind, mesh=mesh, geoms=geoms, mass=float(mass),
                       com=np.asarray(com, float), inertia=np.asarray(inertia, float),
                       params=params, yaw_symmetry=sym, long_axis_yaw=angle)


def _transform_geom(g: CollisionGeom, T: np.ndarray) -> CollisionGeom:
    R, t = T[:3, :3], T[:3, 3]
    if g.kind == "mesh":
        return CollisionGeom("mesh", vertices=g.vertices @ R.T + t, faces=g.faces)
    Rg = quat_to_mat_trimesh(g.quat)
    return CollisionGeom(g.kind, pos=R @ g.pos + t, quat=mat_to_quat_trimesh(R @ Rg), size=g.size)


def stable_rest(mesh: trimesh.Trimesh, rng: np.random.Generator) -> np.ndarray:
    """A stable resting transform of a convex mesh, drawn with trimesh's pose probabilities."""
    transforms, probs = trimesh.poses.compute_stable_poses(mesh.convex_hull, n_samples=1)
    probs = np.asarray(probs, float)
    probs = probs / probs.sum()
    return transforms[rng.choice(len(probs), p=probs)]


# --------------------------------------------------------------------------- training shapes

DEFAULT_SIZE_RANGES: dict[str, dict[str, tuple[float, float]]] = {
    # all in metres; overridden by params.yaml (objects.sizes)
    "box": {"x": (0.02, 0.10), "y": (0.02, 0.10), "z": (0.02, 0.10)},
    "cylinder": {"radius": (0.012, 0.045), "length": (0.03, 0.16)},
    "sphere": {"radius": (0.015, 0.045)},
    "prism": {"side": (0.03, 0.09), "length": (0.04, 0.14)},
    "card": {"length": (0.05, 0.09), "width": (0.03, 0.06), "thickness": (0.001, 0.003)},
    "capsule": {"radius": (0.008, 0.025), "length": (0.05, 0.16)},
    "ellipsoid": {"a": (0.015, 0.05), "b": (0.015, 0.05), "c": (0.015, 0.04)},
}


def sample_params(kind: str, rng: np.random.Generator,
                  ranges: dict[str, dict[str, tuple[float, float]]] | None = None) -> dict:
    """Draw the size parameters of a training shape uniformly from its ranges."""
    ranges = ranges or DEFAULT_SIZE_RANGES
    if kind not in TRAINING_TYPES:
        raise ValueError(f"unknown object type {kind!r}; expected one of {', '.join(TRAINING_TYPES)}")
    out = {}
    for key, (lo, hi) in ranges[kind].items():
        if not (0 < lo <= hi):
            raise ValueError(f"size range {kind}.{key} = [{lo}, {hi}] must satisfy 0 < lo <= hi")
        out[key] = float(rng.uniform(lo, hi))
    return out


def shape_extents(kind: str, params: dict) -> tuple[float, float, float]:
    """The sorted extents (e1 >= e2 >= e3) [m] of a training shape, from its size parameters
    alone (no mesh is built): what the gesture rule needs, in microseconds."""
    p = params
    if kind == "box":
        e = (p["x"], p["y"], p["z"])
    elif kind == "card":
        e = (p["length"], p["width"], p["thickness"])
    elif kind == "cylinder":
        e = (2 * p["radius"], 2 * p["radius"], p["length"])
    elif kind == "sphere":
        e = (2 * p["radius"],) * 3
    elif kind == "capsule":
        e = (2 * p["radius"], 2 * p["radius"], max(p["length"], 2 * p["radius"]))
    elif kind == "ellipsoid":
        e = (2 * p["a"], 2 * p["b"], 2 * p["c"])
    elif kind == "prism":
        e = (p["side"], p["side"] * np.sqrt(3) / 2, p["length"])
    else:
        raise ValueError(f"unknown object type {kind!r}; expected one of {', '.join(TRAINING_TYPES)}")
    return tuple(sorted((float(v) for v in e), reverse=True))


def make_shape(kind: str, params: dict, rng: np.random.Generator, density: float = 500.0,
               name: str | None = None) -> ObjectModel:
    """Build a training shape of ``kind`` with sizes ``params`` (metres) in a stable pose.

    ``rng`` chooses among the shape's stable resting poses. ``density`` in kg/m^3.
    """
    if not density > 0:
        raise ValueError(f"density must be positive, got {density}")
    name = name or kind
    p = dict(params)
    for k, v in p.items():
        if not (np.isfinite(v) and v > 0):
            raise ValueError(f"{kind} size {k}={v} must be a positive number of metres")
    sym_fp = False
    sym_period = None
    if kind == "box" or kind == "card":
        if kind == "box":
            size = np.array([p["x"], p["y"], p["z"]])
        else:
            if p["thickness"] < MIN_THICKNESS_M:
                raise ValueError(f"card thickness {p['thickness']} m is below {MIN_THICKNESS_M} m")
            size = np.array([p["length"], p["width"], p["thickness"]])
        mesh = trimesh.creation.box(size)
        geoms = [CollisionGeom("box", size=size / 2)]
        rest = stable_rest(mesh, rng) if kind == "box" else np.eye(4)
    elif kind == "cylinder":
        r, h = p["radius"], p["length"]
        mesh = trimesh.creation.cylinder(radius=r, height=h, sections=48)
        geoms = [CollisionGeom("cylinder", size=np.array([r, h / 2]))]
        # standing on its cap or lying on its side, with trimesh's probabilities
        rest = stable_rest(trimesh.creation.cylinder(radius=r, height=h, sections=16), rng)
        sym_fp = abs(rest[2, 2]) > 0.99  # axis vertical
    elif kind == "sphere":
        r = p["radius"]
        mesh = trimesh.creation.icosphere(subdivisions=3, radius=r)
        geoms = [CollisionGeom("sphere", size=np.array([r]))]
        rest = np.eye(4)
        sym_fp = True
    elif kind == "capsule":
        r, L = p["radius"], p["length"]
        cyl = max(L - 2 * r, 1e-4)
        mesh = trimesh.creation.capsule(height=cyl, radius=r, count=[24, 24])
        geoms = [CollisionGeom("capsule", size=np.array([r, cyl / 2]))]
        rest = rotation_between([0, 0, 1], [1, 0, 0])  # lying down: its only stable pose
    elif kind == "ellipsoid":
        ax = np.array([p["a"], p["b"], p["c"]])
        mesh = trimesh.creation.icosphere(subdivisions=3, radius=1.0)
        mesh.apply_scale(ax)
        geoms = [CollisionGeom("ellipsoid", size=ax)]
        # the only stable pose: shortest axis vertical
        rest = rotation_between(np.eye(3)[int(np.argmin(ax))], [0, 0, 1])
        horiz = np.delete(ax, int(np.argmin(ax)))
        sym_fp = bool(horiz.max() / horiz.min() < 1.15)
    elif kind == "prism":
        s, L = p["side"], p["length"]
        h = s * np.sqrt(3) / 2  # equilateral cross-section of side s
        tri = np.array([[-s / 2, -h / 3], [s / 2, -h / 3], [0, 2 * h / 3]])
        verts = np.array([[x, y, z] for z in (-L / 2, L / 2) for x, y in tri])
        mesh = trimesh.Trimesh(verts, process=True).convex_hull
        geoms = [CollisionGeom("mesh", vertices=mesh.vertices.copy(), faces=mesh.faces.copy())]
        rest = stable_rest(mesh, rng)
        if abs(rest[2, 2]) > 0.99:  # standing on a triangular end: 3-fold footprint
            sym_period = np.pi / 3  # 2pi/3 symmetry of a line direction (mod pi)
    else:
        raise ValueError(f"unknown object type {kind!r}; expected one of {', '.join(TRAINING_TYPES)}")
    mass = float(density * mesh.volume)
    obj = finish_object(name, kind, mesh, geoms, mass, p, symmetric_footprint=sym_fp, rest=rest)
    if sym_period is not None:
        obj.yaw_symmetry = sym_period
    return obj


def random_training_object(rng: np.random.Generator, kind: str | None = None, density=(300.0, 900.0),
                           ranges=None, name: str | None = None) -> ObjectModel:
    """Draw a training object: type (uniform over :data:`TRAINING_TYPES` unless given),
    sizes from ``ranges`` and density uniform in ``density`` (kg/m^3)."""
    kind = kind or TRAINING_TYPES[int(rng.integers(len(TRAINING_TYPES)))]
    params = sample_params(kind, rng, ranges)
    dens = float(rng.uniform(*density))
    obj = make_shape(kind, params, rng, density=dens, name=name)
    obj.params["density"] = dens
    return obj


# --------------------------------------------------------------------------- mesh files

def _load_trimesh(path: Path, scale: float) -> trimesh.Trimesh:
    if not path.exists():
        raise FileNotFoundError(f"mesh file not found: {path}")
    if path.suffix.lower() not in (".stl", ".obj", ".ply", ".off", ".glb"):
        raise MeshError(f"{path}: unsupported mesh format {path.suffix!r} (use OBJ or STL)")
    try:
        loaded = trimesh.load(str(path), force="mesh", process=True)
    except Exception as exc:  # trimesh raises many types for corrupt files
        raise MeshError(f"{path}: cannot be read as a mesh ({type(exc).__name__}: {exc})") from exc
    if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0 or len(loaded.vertices) < 4:
        raise MeshError(f"{path}: the mesh is empty (no faces)")
    if not np.all(np.isfinite(loaded.vertices)):
        raise MeshError(f"{path}: the mesh has non-finite vertex coordinates")
    if not (np.isfinite(scale) and scale > 0):
        raise MeshError(f"{path}: scale must be a positive number, got {scale}")
    loaded.apply_scale(scale)
    ext = loaded.extents
    with np.errstate(invalid="ignore", divide="ignore"):  # a flat mesh has no centre of mass
        try:
            hull_volume = float(loaded.convex_hull.volume)
        except Exception:  # Qhull fails on coplanar points
            hull_volume = 0.0
    if not hull_volume >= 1e-12 or ext.min() < 1e-6:
        raise MeshError(f"{path}: the mesh has zero volume (flat or degenerate: extents {ext} m)")
    problem = extent_problem(ext)
    if problem:
        raise MeshError(f"{path}: absurd size, {problem}" + (" (is it in millimetres? pass a scale such as 0.001)"
                                                            if ext.max() > MAX_EXTENT_M else " (is the scale right?)"))
    return loaded


def extent_problem(extents) -> str | None:
    """What is wrong with an object of axis-aligned size ``extents`` [m] (its largest extent
    outside [:data:`MIN_EXTENT_M`, :data:`MAX_EXTENT_M`]), or ``None``."""
    e = float(np.max(extents))
    if e > MAX_EXTENT_M:
        return f"largest extent {e:.3g} m > {MAX_EXTENT_M} m"
    if e < MIN_EXTENT_M:
        return f"largest extent {e:.3g} m < {MIN_EXTENT_M} m"
    return None


def _load_hulls(paths: list[Path], scale: float, owner: Path) -> list[trimesh.Trimesh]:
    """Convex collision hulls from files; slivers (< 1 mm^3, e.g. CoACD leftovers) are dropped."""
    hulls = []
    for hp in paths:
        if not hp.exists():
            raise FileNotFoundError(f"hull file not found: {hp}")
        try:
            m = trimesh.load(str(hp), force="mesh")
        except Exception as exc:
            raise MeshError(f"{hp}: cannot be read as a mesh ({type(exc).__name__}: {exc})") from exc
        if not isinstance(m, trimesh.Trimesh) or len(m.vertices) < 4:
            continue
        m.apply_scale(scale)
        try:
            hull = m.convex_hull
        except Exception:
            continue
        if float(hull.volume) > 1e-9:
            hulls.append(hull)
    if not hulls:
        raise MeshError(f"{owner}: none of its {len(paths)} hull files is a solid convex piece")
    return hulls


DECOMPOSITION_PRESETS: dict[str, dict] = {
    # "default": the threshold and part cap given to convex_decomposition (0.08, 8), CoACD's
    # other settings at its own defaults; its cache key is the one every existing entry has
    "default": {},
    # "fast": a coarser concavity threshold, fewer parts, coarser voxelisations and a smaller
    # tree search: several times faster, rougher hulls (each piece still convex)
    "fast": {"threshold": 0.15, "max_hulls": 6, "preprocess_resolution": 30, "resolution": 1000,
             "mcts_nodes": 10, "mcts_iterations": 60, "mcts_max_depth": 2},
}
"""CoACD settings by preset name (``--decomposition`` of the command line)."""


def decomposition_settings(preset: str = "default", max_hulls: int = 8, threshold: float = 0.08) -> dict:
    """The CoACD settings of ``preset``: ``max_hulls``, ``threshold`` and any other
    ``coacd.run_coacd`` keywords (a preset's own threshold and part cap replace the given ones)."""
    if preset not in DECOMPOSITION_PRESETS:
        raise ValueError(f"unknown decomposition preset {preset!r}; expected one of "
                         f"{', '.join(DECOMPOSITION_PRESETS)}")
    return {"max_hulls": int(max_hulls), "threshold": float(threshold), **DECOMPOSITION_PRESETS[preset]}


def decomposition_cache_path(mesh: trimesh.Trimesh, max_hulls: int = 8, threshold: float = 0.08,
                             cache_dir: Path | None = None, preset: str = "default") -> Path:
    """The cache file of ``mesh``'s CoACD decomposition: a hash of its vertices, faces, the settings
    and :func:`decomposition_code_key` (the CoACD and trimesh versions and the decomposing code)."""
    st = decomposition_settings(preset, max_hulls, threshold)
    extra = {k: v for k, v in st.items() if k not in ("max_hulls", "threshold")}
    key = [max_hulls, threshold] if not DECOMPOSITION_PRESETS[preset] else \
        [st["max_hulls"], st["threshold"], dict(sorted(extra.items()))]
    h = hashlib.sha256()
    h.update(np.ascontiguousarray(mesh.vertices, dtype=np.float64).tobytes())
    h.update(np.ascontiguousarray(mesh.faces, dtype=np.int64).tobytes())
    h.update(json.dumps(key).encode())
    h.update(decomposition_code_key().encode())
    return Path(cache_dir or CACHE_DIR / "coacd") / f"{h.hexdigest()[:24]}.npz"


@functools.cache
def decomposition_code_key() -> str:
    """What a decomposition depends on besides the mesh and the settings: the CoACD and trimesh versions
    and the source of :func:`convex_decomposition` (part of the cache key: a change recomputes)."""
    from importlib.metadata import version

    src = inspect.getsource(convex_decomposition)
    return f"coacd {version('coacd')}; trimesh {version('trimesh')}; {hashlib.sha256(src.encode()).hexdigest()[:16]}"


def needs_decomposition(mesh: trimesh.Trimesh) -> bool:
    """False when ``mesh`` is its own single convex piece (no CoACD run)."""
    return not (mesh.is_volume and mesh.is_convex)


def convex_decomposition(mesh: trimesh.Trimesh, max_hulls: int = 8, threshold: float = 0.08,
                         cache_dir: Path | None = None, preset: str = "default") -> list[trimesh.Trimesh]:
    """Convex pieces of ``mesh``: the mesh itself if convex, else CoACD's (cached on disk).

    The cache key is a hash of the vertices, faces and CoACD settings (:func:`decomposition_cache_path`),
    so a changed mesh, or another ``preset`` (:data:`DECOMPOSITION_PRESETS`), is decomposed again.
    """
    if not needs_decomposition(mesh):
        return [mesh.convex_hull]
    st = decomposition_settings(preset, max_hulls, threshold)
    path = decomposition_cache_path(mesh, max_hulls, threshold, cache_dir, preset)
    if path.exists():
        with np.load(path, allow_pickle=False) as z:
            n = int(z["n"])
            return [trimesh.Trimesh(z[f"v{i}"], z[f"f{i}"]) for i in range(n)]
    import coacd

    coacd.set_log_level("error")
    extra = {k: v for k, v in st.items() if k not in ("max_hulls", "threshold")}
    parts = coacd.run_coacd(coacd.Mesh(mesh.vertices, mesh.faces), threshold=st["threshold"],
                            max_convex_hull=st["max_hulls"], seed=0, **extra)
    hulls = [trimesh.Trimesh(v, f).convex_hull for v, f in parts]
    path.parent.mkdir(parents=True, exist_ok=True)
    arrays = {"n": np.array(len(hulls))}
    for i, hm in enumerate(hulls):
        arrays[f"v{i}"], arrays[f"f{i}"] = hm.vertices, hm.faces
    with atomic_path(path, suffix=".npz") as tmp:  # an interrupted run never leaves a half-written cache entry
        np.savez(tmp, **arrays)
    return hulls


def _decompose_file(args) -> str:
    """Worker of :func:`predecompose`: decompose (and cache) one mesh file; '' or the error."""
    path, scale, preset, cache_dir = args
    try:
        convex_decomposition(_load_trimesh(Path(path), scale), cache_dir=cache_dir, preset=preset)
    except Exception as exc:  # reported; loading the object later reports (and skips) it again
        return f"{type(exc).__name__}: {exc}"
    return ""


def predecompose(meshes, preset: str = "default", n_workers: int = 0, cache_dir: Path | None = None,
                 progress: bool = True) -> dict:
    """Decompose, in parallel, those mesh files of ``meshes`` (``(path, scale)`` pairs) that have
    no cache entry yet, so that loading them later costs no CoACD run.

    Convex meshes need none and cached ones are skipped; the rest go to a pool of ``n_workers``
    spawned processes (this one for 0 or 1) with a progress bar per mesh. A mesh that cannot be
    read is left for the loader to report. Returns the paths by outcome: ``decomposed``,
    ``cached``, ``convex``, ``unreadable`` and ``failed`` (path -> error), and the ``preset``.
    """
    from dyngrasp.infra.parallel import pmap

    decomposition_settings(preset)  # an unknown preset fails here, before any work
    out = {"preset": preset, "decomposed": [], "cached": [], "convex": [], "unreadable": [], "failed": {}}
    todo = []
    for path, scale in meshes:
        try:
            mesh = _load_trimesh(Path(path), scale)
        except (MeshError, FileNotFoundError):
            out["unreadable"].append(str(path))
            continue
        if not needs_decomposition(mesh):
            out["convex"].append(str(path))
        elif decomposition_cache_path(mesh, cache_dir=cache_dir, preset=preset).exists():
            out["cached"].append(str(path))
        else:
            todo.append((str(path), float(scale), preset, cache_dir))
    if not todo:
        return out
    errors = pmap(_decompose_file, todo, n_workers, desc="convex decomposition", progress=progress, unit="mesh")
    results = [(job[0], err) for job, err in zip(todo, errors)]
    for path, err in sorted(results, key=lambda r: r[0]):
        if err:
            out["failed"][path] = err
        else:
            out["decomposed"].append(path)
    return out


def load_mesh_object(path: str | Path, mass: float | None = None, density: float = 500.0,
                     scale: float = 1.0, hull_paths: list[Path] | None = None,
                     rng: np.random.Generator | None = None, name: str | None = None,
                     decomposition: str = "default") -> ObjectModel:
    """Load a mesh file (OBJ/STL) as an object in its most probable resting pose.

    ``mass`` in kg (else from ``density`` in kg/m^3 and the mesh volume); ``scale``
    multiplies the coordinates (0.001 for a mesh in millimetres). Collision geoms
    are ``hull_paths`` when given (e.g. the YCB hulls), else a convex
    decomposition with the CoACD preset ``decomposition`` (:data:`DECOMPOSITION_PRESETS`).
    ``rng`` draws the resting pose by probability; without it the most probable pose is used.
    """
    path = Path(path)
    mesh = _load_trimesh(path, scale)
    if hull_paths:
        hulls = _load_hulls([Path(hp) for hp in hull_paths], scale, path)
    else:
        hulls = convex_decomposition(mesh, preset=decomposition)
    solid = trimesh.util.concatenate(hulls)
    if mass is None:
        vol = float(mesh.volume) if mesh.is_volume else float(sum(hm.volume for hm in hulls))
        mass = density * vol
    if not (mass > 0 and np.isfinite(mass)):
        raise MeshError(f"{path}: mass must be positive, got {mass}")
    # COM and inertia from the solid: the mesh when watertight, else the union of hulls
    if mesh.is_volume:
        com, inertia = _mass_properties(mesh, mass)
    else:
        vols = np.array([hm.volume for hm in hulls])
        parts = [_mass_properties(hm, mass * v / vols.sum()) + (mass * v / vols.sum(),)
                 for hm, v in zip(hulls, vols)]
        com = sum(m * c for c, _, m in parts) / mass
        inertia = np.zeros((3, 3))
        for c, I, m in parts:
            d = c - com
            inertia += I + m * (d @ d * np.eye(3) - np.outer(d, d))
    transforms, probs = trimesh.poses.compute_stable_poses(solid.convex_hull, center_mass=com,
                                                           n_samples=1)
    probs = np.asarray(probs, float)
    idx = int(np.argmax(probs)) if rng is None else int(rng.choice(len(probs), p=probs / probs.sum()))
    geoms = [CollisionGeom("mesh", vertices=hm.vertices.copy(), faces=hm.faces.copy()) for hm in hulls]
    return finish_object(name or path.stem, "mesh", mesh, geoms, mass,
                         {"file": str(path), "scale": scale, "pose_probability": float(probs[idx])},
                         rest=transforms[idx], com=com, inertia=inertia)


# --------------------------------------------------------------------------- YCB

def ycb_index(ycb_dir: Path | None = None) -> dict[str, dict]:
    """The YCB ``objects.json`` (name -> mass_kg, extents_m, test50, ...)."""
    ycb_dir = Path(ycb_dir or YCB_DIR)
    f = ycb_dir / "objects.json"
    if not f.is_file():
        raise FileNotFoundError(f"YCB index not found: {f}")
    return json.loads(f.read_text())


def ycb_test50(ycb_dir: Path | None = None) -> list[str]:
    """Names of the 50 fixed YCB test objects."""
    return sorted(n for n, v in ycb_index(ycb_dir).items() if v.get("test50"))


def ycb_development(ycb_dir: Path | None = None) -> list[str]:
    """The YCB objects outside test50: a development set (never trained on, never reported)."""
    test = set(ycb_test50(ycb_dir))
    return sorted(n for n in ycb_index(ycb_dir) if n not in test)


def load_object_folder(folder: str | Path, mass: float | None = None, density: float = 500.0,
                       scale: float = 1.0, rng: np.random.Generator | None = None,
                       decomposition: str = "default") -> ObjectModel:
    """Load a folder laid out like the YCB ones: ``mesh.stl`` plus ``hull_*.stl`` (without hull
    files, ``mesh.stl`` is decomposed with the CoACD preset ``decomposition``)."""
    folder = Path(folder)
    mesh = folder / "mesh.stl"
    if not mesh.exists():
        raise FileNotFoundError(f"object folder {folder} has no mesh.stl")
    hulls = sorted(folder.glob("hull_*.stl"))
    return load_mesh_object(mesh, mass=mass, density=density, scale=scale, hull_paths=hulls or None,
                            rng=rng, name=folder.name, decomposition=decomposition)


def load_ycb(name: str, ycb_dir: Path | None = None, rng: np.random.Generator | None = None) -> ObjectModel:
    """Load YCB object ``name`` with its catalogue mass and CoACD hulls."""
    ycb_dir = Path(ycb_dir or YCB_DIR)
    index = ycb_index(ycb_dir)
    if name not in index:
        raise KeyError(f"unknown YCB object {name!r} (not in {ycb_dir / 'objects.json'})")
    obj = load_object_folder(ycb_dir / name, mass=float(index[name]["mass_kg"]), rng=rng)
    obj.params["ycb"] = name
    return obj


def size_ranges_from_params(params: dict) -> dict[str, dict[str, tuple[float, float]]]:
    """The training shapes' size ranges of params ``objects.sizes`` (m)."""
    return {k: {d: tuple(map(float, r)) for d, r in v.items()} for k, v in params["objects"]["sizes"].items()}
