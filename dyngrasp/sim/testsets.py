"""The evaluation object sets: shapes, sizes and objects never seen in training.

The grasp networks are trained only on the seven basic shape types of
:data:`dyngrasp.sim.objects.TRAINING_TYPES`, with sizes drawn from
:data:`dyngrasp.sim.objects.DEFAULT_SIZE_RANGES`. They are evaluated on three sets
(paper section 4.1: unseen shapes 93.4 %, YCB 92.0 %, thin 100 % success):

``"unseen"`` (:data:`UNSEEN_SPECS`)
    Five shape kinds that are not training types -- a torus, a cone, a hexagonal
    prism, an L-shaped block and a hollow mug (concave, open-topped) -- each at
    two or more hand-sized scales, plus each of the seven training types at a size
    outside its training range (e.g. a box 11 cm long, a sphere of radius 5 cm).
    Unseen in kind or in size.
``"thin"`` (:data:`THIN_SPECS`)
    Flat objects that lie on the table with a thickness of 1 to 6 mm: cards 1, 2
    and 3 mm thick, a coin, a plate and flat triangular tiles. The coin, plate and
    tiles are not training types; the cards are the training type ``card`` (sizes
    inside its range) and are unseen only as instances: this set measures picking
    flat things up off the table rather than generalisation to new shapes.
``"thin_dev"`` (:data:`THIN_DEV_SPECS`)
    The thin set's development twin: the same kinds (cards 1, 2 and 3 mm thick, a
    coin, a plate, triangular tiles) at other sizes, for choosing designs on flat
    objects without looking at the thin test set; never reported as a result.
``"ycb"``
    The 50 fixed YCB test objects (:func:`dyngrasp.sim.objects.ycb_test50`), scanned
    household objects loaded in their most probable resting pose; no YCB object is
    ever used in training.

Every object follows :mod:`dyngrasp.sim.objects`: an :class:`~dyngrasp.sim.objects.ObjectModel`
in a stable resting pose on a table at z = 0 with its footprint centre at the origin,
SI units (m, kg, rad), collision geometry made of MuJoCo primitives or convex meshes
(concave objects are built from several convex pieces by hand, no CoACD). The only
randomness is the choice of resting pose of object ``i`` of a set built with seed
``s``, drawn from ``numpy.random.default_rng([s, i])``: the same seed gives identical
objects.
"""
from __future__ import annotations

import numpy as np
import trimesh

from dyngrasp.infra.rng import sample_rng
from dyngrasp.sim import objects
from dyngrasp.sim.geometry import quat_z_to, yaw_quat
from dyngrasp.sim.objects import (MAX_EXTENT_M, MIN_THICKNESS_M, CollisionGeom, ObjectModel, extent_problem,
                                  finish_object, make_shape, stable_rest)

UNSEEN_KINDS: tuple[str, ...] = ("torus", "cone", "hex_prism", "l_block", "mug")
"""Shape kinds of the unseen set that are not training types."""

THIN_KINDS: tuple[str, ...] = ("disc", "tri_plate")
"""Flat shape kinds of the thin set besides the training type ``card``: a disc lying
flat (coin, plate) and an equilateral triangular tile lying on its triangular face."""

SETS: tuple[str, ...] = ("unseen", "thin", "ycb")
"""The valid names of :func:`test_set`."""

DEFAULT_DENSITY = 600.0
"""Density of an unseen or thin object unless :data:`SPEC_DENSITY` names another [kg/m^3]."""

_PARAMS: dict[str, tuple[str, ...]] = {
    "torus": ("major_radius", "minor_radius"),
    "cone": ("radius", "height"),
    "hex_prism": ("side", "length"),
    "l_block": ("long", "short", "width", "thickness"),
    "mug": ("radius", "height", "wall", "bottom"),
    "disc": ("radius", "thickness"),
    "tri_plate": ("side", "thickness"),
}

TORUS_CAPSULES = 12
"""Capsules along the centre circle of a torus (its collision geometry)."""
MUG_WALL_BOXES = 16
"""Boxes forming the wall ring of a mug (its collision geometry, with a bottom disc)."""


# --------------------------------------------------------------------------- the sets

UNSEEN_SPECS: tuple[tuple[str, str, dict], ...] = (
    # new kinds, two sizes each (largest extents 5-10 cm)
    ("torus_66mm", "torus", {"major_radius": 0.025, "minor_radius": 0.008}),
    ("torus_104mm", "torus", {"major_radius": 0.040, "minor_radius": 0.012}),
    ("cone_60x50mm", "cone", {"radius": 0.030, "height": 0.050}),
    ("cone_40x90mm", "cone", {"radius": 0.020, "height": 0.090}),
    ("hex_prism_30x80mm", "hex_prism", {"side": 0.015, "length": 0.080}),
    ("hex_prism_60x40mm", "hex_prism", {"side": 0.030, "length": 0.040}),
    ("l_block_80x50mm", "l_block", {"long": 0.080, "short": 0.050, "width": 0.020, "thickness": 0.020}),
    ("l_block_100x60mm", "l_block", {"long": 0.100, "short": 0.060, "width": 0.025, "thickness": 0.015}),
    ("mug_80x90mm", "mug", {"radius": 0.040, "height": 0.090, "wall": 0.004, "bottom": 0.006}),
    ("mug_60x60mm", "mug", {"radius": 0.030, "height": 0.060, "wall": 0.003, "bottom": 0.005}),
    # training types at sizes outside their training ranges (the parameter out of range is named)
    ("box_long_110mm", "box", {"x": 0.110, "y": 0.030, "z": 0.025}),  # x > 10 cm
    ("box_cube_15mm", "box", {"x": 0.015, "y": 0.015, "z": 0.015}),  # all < 2 cm
    ("cylinder_disc_20mm", "cylinder", {"radius": 0.030, "length": 0.020}),  # length < 3 cm
    ("cylinder_rod_8mm", "cylinder", {"radius": 0.008, "length": 0.120}),  # radius < 12 mm
    ("sphere_r50mm", "sphere", {"radius": 0.050}),  # radius > 45 mm
    ("sphere_r12mm", "sphere", {"radius": 0.012}),  # radius < 15 mm
    ("prism_thin_25mm", "prism", {"side": 0.025, "length": 0.120}),  # side < 3 cm
    ("card_large_110mm", "card", {"length": 0.110, "width": 0.065, "thickness": 0.002}),  # length, width
    ("capsule_long_180mm", "capsule", {"radius": 0.015, "length": 0.180}),  # length > 16 cm
    ("ellipsoid_flat_120mm", "ellipsoid", {"a": 0.060, "b": 0.030, "c": 0.012}),  # a > 5 cm, c < 15 mm
)
"""The unseen set: ``(name, kind, params)`` with sizes in metres."""

THIN_SPECS: tuple[tuple[str, str, dict], ...] = (
    ("card_60x40x1mm", "card", {"length": 0.060, "width": 0.040, "thickness": 0.001}),
    ("card_90x55x1mm", "card", {"length": 0.090, "width": 0.055, "thickness": 0.001}),
    ("card_70x45x2mm", "card", {"length": 0.070, "width": 0.045, "thickness": 0.002}),
    ("card_50x35x3mm", "card", {"length": 0.050, "width": 0.035, "thickness": 0.003}),
    ("card_85x54x3mm", "card", {"length": 0.085, "width": 0.054, "thickness": 0.003}),
    ("coin_24x2mm", "disc", {"radius": 0.012, "thickness": 0.002}),
    ("plate_140x6mm", "disc", {"radius": 0.070, "thickness": 0.006}),
    ("triangle_50x3mm", "tri_plate", {"side": 0.050, "thickness": 0.003}),
    ("triangle_60x4mm", "tri_plate", {"side": 0.060, "thickness": 0.004}),
    ("triangle_70x5mm", "tri_plate", {"side": 0.070, "thickness": 0.005}),
)
"""The thin set: ``(name, kind, params)`` with sizes in metres."""

THIN_DEV_SPECS: tuple[tuple[str, str, dict], ...] = (
    # the thin set's kinds and thicknesses, each at a size that no thin test object has
    ("card_55x38x1mm", "card", {"length": 0.055, "width": 0.038, "thickness": 0.001}),
    ("card_80x50x1mm", "card", {"length": 0.080, "width": 0.050, "thickness": 0.001}),
    ("card_62x42x2mm", "card", {"length": 0.062, "width": 0.042, "thickness": 0.002}),
    ("card_58x36x3mm", "card", {"length": 0.058, "width": 0.036, "thickness": 0.003}),
    ("card_75x50x3mm", "card", {"length": 0.075, "width": 0.050, "thickness": 0.003}),
    ("coin_26x2mm", "disc", {"radius": 0.013, "thickness": 0.002}),
    ("plate_120x5mm", "disc", {"radius": 0.060, "thickness": 0.005}),
    ("triangle_45x3mm", "tri_plate", {"side": 0.045, "thickness": 0.003}),
    ("triangle_55x4mm", "tri_plate", {"side": 0.055, "thickness": 0.004}),
    ("triangle_65x5mm", "tri_plate", {"side": 0.065, "thickness": 0.005}),
)
"""The thin development set (``"thin_dev"``): ``(name, kind, params)`` with sizes in metres."""

MATERIAL_DENSITY: dict[str, float] = {
    # kg/m^3
    "melamine": 1200.0,  # plastic mugs, ~130 g
    "pvc": 900.0,  # plastic cards (ISO/IEC 7810 cards are PVC), 2-13 g
    "coin_metal": 7000.0,  # brass / steel coins, ~6 g
    "ceramic": 2000.0,  # a side plate, ~185 g
    "acrylic": 1200.0,  # acrylic tiles, 4-13 g
}
"""The materials of the unseen and thin objects that are not :data:`DEFAULT_DENSITY`'s
(wood / plastic foam-like, 600 kg/m^3)."""

SPEC_MATERIAL: dict[str, str] = {
    **{name: "melamine" for name in ("mug_80x90mm", "mug_60x60mm")},
    **{name: "pvc" for name in ("card_60x40x1mm", "card_90x55x1mm", "card_70x45x2mm", "card_50x35x3mm",
                                "card_85x54x3mm", "card_large_110mm",
                                # the thin development set: the same materials
                                "card_55x38x1mm", "card_80x50x1mm", "card_62x42x2mm", "card_58x36x3mm",
                                "card_75x50x3mm")},
    **{name: "coin_metal" for name in ("coin_24x2mm", "coin_26x2mm")},
    **{name: "ceramic" for name in ("plate_140x6mm", "plate_120x5mm")},
    **{name: "acrylic" for name in ("triangle_50x3mm", "triangle_60x4mm", "triangle_70x5mm",
                                    "triangle_45x3mm", "triangle_55x4mm", "triangle_65x5mm")},
}
"""The material of each spec that is not made of the default material."""

SPEC_DENSITY: dict[str, float] = {name: MATERIAL_DENSITY[m] for name, m in SPEC_MATERIAL.items()}
"""Per-spec densities [kg/m^3] that differ from :data:`DEFAULT_DENSITY` (from their material)."""


# --------------------------------------------------------------------------- validation

def _check_params(kind: str, params: dict) -> dict[str, float]:
    need = _PARAMS[kind]
    missing = [k for k in need if k not in params]
    extra = [k for k in params if k not in need]
    if missing or extra:
        raise ValueError(f"{kind} needs exactly the size parameters {', '.join(need)} (metres); "
                         f"missing: {missing or 'none'}, unexpected: {extra or 'none'}")
    p = {}
    for k in need:
        v = params[k]
        try:
            v = float(v)
        except (TypeError, ValueError):
            raise ValueError(f"{kind} size {k}={params[k]!r} must be a positive number of metres") from None
        if not (np.isfinite(v) and v > 0):
            raise ValueError(f"{kind} size {k}={params[k]!r} must be a positive number of metres")
        p[k] = v
    return p


def _check_density(density: float) -> float:
    if not (np.isfinite(density) and density > 0):
        raise ValueError(f"density must be a positive number of kg/m^3, got {density}")
    return float(density)


def _check_extent(kind: str, obj: ObjectModel) -> ObjectModel:
    problem = extent_problem(obj.extents)
    if problem:
        raise ValueError(f"{kind} {obj.name!r}: {problem} (sizes are in metres"
                         + (", not millimetres)" if obj.extents.max() > MAX_EXTENT_M else ")"))
    return obj


# --------------------------------------------------------------------------- geometry helpers

def _mesh_geom(mesh: trimesh.Trimesh) -> CollisionGeom:
    hull = mesh.convex_hull
    return CollisionGeom("mesh", vertices=hull.vertices.copy(), faces=hull.faces.copy())


def _combine(parts) -> tuple[float, np.ndarray, np.ndarray]:
    """Total mass, COM and inertia about the COM of solid parts ``(mass, com, inertia_about_com)``."""
    mass = float(sum(m for m, _, _ in parts))
    com = sum(m * np.asarray(c, float) for m, c, _ in parts) / mass
    inertia = np.zeros((3, 3))
    for m, c, I in parts:
        d = np.asarray(c, float) - com
        inertia += I + m * (d @ d * np.eye(3) - np.outer(d, d))
    return mass, com, inertia


def _tube(r_in: float, r_out: float, h: float, z0: float, density: float):
    """Mass properties of a solid (r_in = 0) or hollow cylinder on the z axis from z0 to z0 + h."""
    m = density * np.pi * (r_out**2 - r_in**2) * h
    s = r_out**2 + r_in**2
    ixx = m * (3 * s + h**2) / 12
    return m, np.array([0.0, 0.0, z0 + h / 2]), np.diag([ixx, ixx, m * s / 2])


def _extrude(poly_xy: np.ndarray, triangles: np.ndarray, thickness: float) -> trimesh.Trimesh:
    """A prism over a planar polygon (counter-clockwise vertices, triangulated) from z = 0 up."""
    mesh = trimesh.creation.extrude_triangulation(np.asarray(poly_xy, float), np.asarray(triangles),
                                                  thickness)
    if not mesh.is_volume:
        raise AssertionError("extruded polygon is not a closed volume")  # a bug here, not bad input
    return mesh


# --------------------------------------------------------------------------- new kinds

def _torus(p, rng, density, name):
    R, r = p["major_radius"], p["minor_radius"]
    if not r < R:
        raise ValueError(f"torus minor_radius {r} m must be smaller than major_radius {R} m "
                         "(otherwise it has no hole and intersects itself)")
    mesh = trimesh.creation.torus(major_radius=R, minor_radius=r, major_sections=48, minor_sections=16)
    # a ring of capsules whose chords deviate from the centre circle by the same amount
    # inwards (chord midpoints) and outwards (chord ends)
    n = TORUS_CAPSULES
    half = np.pi / n
    r_end = 2 * R / (1 + np.cos(half))
    geoms = []
    for k in range(n):
        theta = (2 * k + 1) * half
        radial = np.array([np.cos(theta), np.sin(theta), 0.0])
        tangent = np.array([-np.sin(theta), np.cos(theta), 0.0])
        geoms.append(CollisionGeom("capsule", pos=r_end * np.cos(half) * radial, quat=quat_z_to(tangent),
                                   size=np.array([r, r_end * np.sin(half)])))
    return finish_object(name, "torus", mesh, geoms, density * float(mesh.volume), p, symmetric_footprint=True)


def _cone(p, rng, density, name):
    mesh = trimesh.creation.cone(radius=p["radius"], height=p["height"], sections=32)  # base at z = 0
    return finish_object(name, "cone", mesh, [_mesh_geom(mesh)], density * float(mesh.volume), p,
                         symmetric_footprint=True)


def _hex_prism(p, rng, density, name):
    mesh = trimesh.creation.cylinder(radius=p["side"], height=p["length"], sections=6)  # convex
    rest = stable_rest(mesh, rng)  # standing on a hexagon or lying on a side face
    obj = finish_object(name, "hex_prism", mesh, [_mesh_geom(mesh)], density * float(mesh.volume), p, rest=rest)
    if abs(rest[2, 2]) > 0.99:  # standing: a hexagonal footprint, 6-fold
        obj.yaw_symmetry = np.pi / 3
    return obj


def _l_block(p, rng, density, name):
    L, S, w, t = p["long"], p["short"], p["width"], p["thickness"]
    if not (w < S <= L):
        raise ValueError(f"l_block needs width < short <= long, got width={w}, short={S}, long={L} m "
                         "(long and short are the outer lengths of the two arms)")
    # the L: arm 1 along x (L x w), arm 2 along y (w x S), sharing the corner square at the origin
    poly = np.array([[0, 0], [L, 0], [L, w], [w, w], [w, S], [0, S]], float)
    tris = np.array([[3, 4, 5], [3, 5, 0], [3, 0, 1], [3, 1, 2]])  # a fan from the reflex corner
    mesh = _extrude(poly, tris, t)
    geoms = [CollisionGeom("box", pos=np.array([L / 2, w / 2, t / 2]), size=np.array([L / 2, w / 2, t / 2])),
             CollisionGeom("box", pos=np.array([w / 2, (S + w) / 2, t / 2]),
                           size=np.array([w / 2, (S - w) / 2, t / 2]))]
    return finish_object(name, "l_block", mesh, geoms, density * float(mesh.volume), p)


def _mug(p, rng, density, name):
    R, H, w, b = p["radius"], p["height"], p["wall"], p["bottom"]
    n = MUG_WALL_BOXES
    half = np.pi / n
    # wall boxes with their outer corners on the outer circle and their inner faces on the inner
    # one: the ring stays inside the visual wall and neighbours overlap at the inner side
    outer = R * np.cos(half)
    box_t = outer - (R - w)
    if not w < R:
        raise ValueError(f"mug wall {w} m must be thinner than its radius {R} m")
    if not b < H:
        raise ValueError(f"mug bottom {b} m must be thinner than its height {H} m")
    if box_t < MIN_THICKNESS_M or b < MIN_THICKNESS_M:
        raise ValueError(f"mug wall {w} m and bottom {b} m must be at least "
                         f"{R * (1 - np.cos(half)) + MIN_THICKNESS_M:.4g} m and {MIN_THICKNESS_M} m "
                         f"(a {n}-box wall ring of radius {R} m)")
    profile = np.array([[0, 0], [R, 0], [R, H], [R - w, H], [R - w, b], [0, b]], float)
    mesh = trimesh.creation.revolve(profile, sections=48)  # walls, rim and bottom: one closed surface
    geoms = [CollisionGeom("cylinder", pos=np.array([0, 0, b / 2]), size=np.array([R - w, b / 2]))]
    rc = outer - box_t / 2
    for k in range(n):
        theta = 2 * k * half
        geoms.append(CollisionGeom("box", pos=np.array([rc * np.cos(theta), rc * np.sin(theta), H / 2]),
                                   quat=yaw_quat(theta), size=np.array([box_t / 2, R * np.sin(half), H / 2])))
    # mass properties of the solid pieces: the bottom disc and the wall tube above it
    mass, com, inertia = _combine([_tube(0.0, R, b, 0.0, density), _tube(R - w, R, H - b, b, density)])
    return finish_object(name, "mug", mesh, geoms, mass, p, symmetric_footprint=True, com=com, inertia=inertia)


def _disc(p, rng, density, name):
    r, t = p["radius"], p["thickness"]
    if t < MIN_THICKNESS_M:
        raise ValueError(f"disc thickness {t} m is below {MIN_THICKNESS_M} m")
    mesh = trimesh.creation.cylinder(radius=r, height=t, sections=48)  # lying flat: axis vertical
    geoms = [CollisionGeom("cylinder", size=np.array([r, t / 2]))]
    return finish_object(name, "disc", mesh, geoms, density * float(mesh.volume), p, symmetric_footprint=True)


def _tri_plate(p, rng, density, name):
    s, t = p["side"], p["thickness"]
    if t < MIN_THICKNESS_M:
        raise ValueError(f"tri_plate thickness {t} m is below {MIN_THICKNESS_M} m")
    h = s * np.sqrt(3) / 2
    tri = np.array([[-s / 2, -h / 3], [s / 2, -h / 3], [0, 2 * h / 3]])
    verts = np.array([[x, y, z] for z in (0.0, t) for x, y in tri])
    mesh = trimesh.Trimesh(verts, process=True).convex_hull  # lying on its triangular face
    obj = finish_object(name, "tri_plate", mesh, [_mesh_geom(mesh)], density * float(mesh.volume), p)
    obj.yaw_symmetry = np.pi / 3  # a triangular footprint (as a standing training prism)
    return obj


_BUILDERS = {"torus": _torus, "cone": _cone, "hex_prism": _hex_prism, "l_block": _l_block, "mug": _mug,
             "disc": _disc, "tri_plate": _tri_plate}


def _build(kind: str, params: dict, rng: np.random.Generator, density: float, name: str | None,
           allowed: tuple[str, ...], what: str) -> ObjectModel:
    if kind not in allowed:
        raise ValueError(f"unknown {what} kind {kind!r}; expected one of {', '.join(allowed)}")
    density = _check_density(density)
    p = _check_params(kind, params)
    return _check_extent(kind, _BUILDERS[kind](p, rng, density, name or kind))


def unseen_shape(kind: str, params: dict, rng: np.random.Generator, density: float = DEFAULT_DENSITY,
                 name: str | None = None) -> ObjectModel:
    """Build a shape of a kind that is not a training type, with sizes ``params`` (metres).

    Kinds (:data:`UNSEEN_KINDS`) and their parameters:

    - ``"torus"``: ``major_radius``, ``minor_radius``; lying flat; collision: a ring of
      :data:`TORUS_CAPSULES` capsules of radius ``minor_radius`` along the centre circle.
    - ``"cone"``: ``radius``, ``height``; standing on its base; one convex mesh.
    - ``"hex_prism"``: ``side`` (circumradius of the hexagon), ``length``; one convex mesh;
      standing on a hexagon or lying on a side face, drawn with ``rng`` by pose probability.
    - ``"l_block"``: ``long``, ``short`` (outer lengths of the two arms), ``width`` (of the
      arms), ``thickness``; lying flat with an L-shaped footprint; two boxes.
    - ``"mug"``: ``radius`` (outer), ``height``, ``wall``, ``bottom``: an open-top hollow
      cylinder standing upright; collision: a bottom disc and :data:`MUG_WALL_BOXES` wall boxes.

    ``density`` in kg/m^3; the mass is that of the solid (for the mug, of its wall and bottom).
    Raises ``ValueError`` for an unknown kind, missing, non-positive or inconsistent sizes.
    """
    return _build(kind, params, rng, density, name, UNSEEN_KINDS, "unseen shape")


def thin_shape(kind: str, params: dict, rng: np.random.Generator, density: float = DEFAULT_DENSITY,
               name: str | None = None) -> ObjectModel:
    """Build a flat object lying on the table, with sizes ``params`` (metres).

    Kinds (:data:`THIN_KINDS`): ``"disc"`` (``radius``, ``thickness``; a coin or a
    rimless plate, lying flat; a cylinder geom) and ``"tri_plate"`` (``side`` of an
    equilateral triangle, ``thickness``; lying on its triangular face; a convex mesh).
    Cards are the training type: use :func:`dyngrasp.sim.objects.make_shape` with ``"card"``.
    """
    return _build(kind, params, rng, density, name, THIN_KINDS, "thin shape")


# --------------------------------------------------------------------------- building the sets

def _specs(which: str) -> tuple[tuple[str, str, dict], ...]:
    if which == "unseen":
        return UNSEEN_SPECS
    if which == "thin":
        return THIN_SPECS
    if which == THIN_DEVELOPMENT_SET:
        return THIN_DEV_SPECS
    raise ValueError(f"unknown test set {which!r}; expected one of {', '.join(SETS + DEVELOPMENT_SETS)}")


def spec_density(name: str) -> float:
    """Density of spec ``name`` [kg/m^3]."""
    return SPEC_DENSITY.get(name, DEFAULT_DENSITY)


def build_spec(which: str, name: str, kind: str, params: dict, rng: np.random.Generator) -> ObjectModel:
    """Build one ``(name, kind, params)`` spec of set ``which`` with its density."""
    density = spec_density(name)
    if kind in objects.TRAINING_TYPES:
        obj = make_shape(kind, params, rng, density=density, name=name)
    elif kind in UNSEEN_KINDS:
        obj = unseen_shape(kind, params, rng, density=density, name=name)
    else:
        obj = thin_shape(kind, params, rng, density=density, name=name)
    obj.params = {"test_set": which, "spec_kind": kind, **{k: float(v) for k, v in params.items()},
                  "density": density}
    return obj


DEVELOPMENT_SET = "ycb_dev"
"""The 28 YCB objects outside test50: for choosing designs, never for reporting."""

THIN_DEVELOPMENT_SET = "thin_dev"
"""The thin set's development twin (:data:`THIN_DEV_SPECS`): for choosing designs, never for reporting."""

DEVELOPMENT_SETS: tuple[str, ...] = (DEVELOPMENT_SET, THIN_DEVELOPMENT_SET)
"""The sets designs are chosen on, in the order their placements are drawn."""


def test_set_names(which: str) -> list[str]:
    """Names of the objects of set ``which`` in order, without building any (``"ycb_dev"``:
    the development objects)."""
    if which == "ycb":
        return list(objects.ycb_test50())
    if which == DEVELOPMENT_SET:
        return objects.ycb_development()
    return [name for name, _, _ in _specs(which)]


def test_object(which: str, index: int, seed: int = 0) -> ObjectModel:
    """Object ``index`` of set ``which``; its resting pose is drawn from ``default_rng([seed, index])``.

    YCB objects take their most probable resting pose (no randomness).
    """
    names = test_set_names(which)
    if not 0 <= index < len(names):
        raise IndexError(f"test set {which!r} has {len(names)} objects, no index {index}")
    if which in ("ycb", DEVELOPMENT_SET):
        obj = objects.load_ycb(names[index], rng=None)
        obj.params = {"test_set": which, "spec_kind": "ycb", **obj.params}
        return obj
    name, kind, params = _specs(which)[index]
    return build_spec(which, name, kind, params, sample_rng(seed, index))


def test_set(which: str, seed: int = 0) -> list[ObjectModel]:
    """All objects of set ``which`` (``"unseen"``, ``"thin"`` or ``"ycb"``), built with ``seed``.

    Object ``i`` is :func:`test_object` ``(which, i, seed)``: the same seed gives identical objects.
    """
    return [test_object(which, i, seed) for i in range(len(test_set_names(which)))]


test_set.__test__ = False  # not pytest tests, despite their names
test_set_names.__test__ = False
test_object.__test__ = False
