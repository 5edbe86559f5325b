"""Ferrari-Canny grasp quality Q1 (the epsilon metric of GraspIt!, L1 wrench space).

``q1(points, normals, mu, center)``: each contact's Coulomb friction cone is linearised into
``n_edges`` edges of unit normal force, ``f_ij = n_i + mu (cos a_j t1_i + sin a_j t2_i)``; its
wrench is ``(f_ij, (p_i - center) x f_ij / torque_scale)``. The grasp wrench space is the
convex hull of all edge wrenches (Minkowski *union*, L1 norm: the total normal force is
bounded by 1), and Q1 is the distance from the origin to the nearest facet of that hull:
the largest disturbance wrench, in any direction, that the grasp can resist per unit of
total normal force. Q1 is 0.0 when the origin is not strictly inside the hull (the grasp is
not force-closure), and for degenerate inputs (too few contacts, coplanar wrenches), never
an exception.

Units: points and center in metres, ``torque_scale`` in metres (torques are divided by it so
that forces and torques are comparable; default: the largest distance from ``center`` to a
contact point, or pass the object's radius, e.g. its largest centre-to-surface distance).
"""
from __future__ import annotations

import numpy as np
from scipy.spatial import ConvexHull, QhullError


def _tangent_basis(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    a = np.where(np.abs(n[:, :1]) < 0.9, np.array([[1.0, 0, 0]]), np.array([[0, 1.0, 0]]))
    t1 = np.cross(n, a)
    t1 /= np.linalg.norm(t1, axis=1, keepdims=True)
    t2 = np.cross(n, t1)
    return t1, t2


def contact_wrenches(points, normals, mu, center, torque_scale: float | None = None,
                     n_edges: int = 8) -> np.ndarray:
    """The (N * n_edges, 6) edge wrenches of the linearised friction cones."""
    p = np.asarray(points, float).reshape(-1, 3)
    n = np.asarray(normals, float).reshape(-1, 3)
    c = np.asarray(center, float).reshape(3)
    if p.shape != n.shape:
        raise ValueError(f"points {p.shape} and normals {n.shape} must have the same shape (N, 3)")
    if not (np.all(np.isfinite(p)) and np.all(np.isfinite(n)) and np.all(np.isfinite(c))):
        raise ValueError("contact points, normals and center must be finite")
    mu_arr = np.asarray(mu, float)
    if mu_arr.ndim > 1 or (mu_arr.ndim == 1 and len(mu_arr) != len(p)):
        raise ValueError(f"mu must be a number or one per contact, got shape {mu_arr.shape}")
    if not (np.all(np.isfinite(mu_arr)) and np.all(mu_arr >= 0)):
        raise ValueError(f"friction coefficient mu must be >= 0, got {mu}")
    if n_edges < 3:
        raise ValueError(f"n_edges must be >= 3, got {n_edges}")
    if len(p) == 0:
        return np.zeros((0, 6))
    norms = np.linalg.norm(n, axis=1, keepdims=True)
    if np.any(norms < 1e-12):
        raise ValueError("contact normals must be non-zero")
    n = n / norms
    r = p - c
    if torque_scale is None:
        torque_scale = float(np.linalg.norm(r, axis=1).max())
    if not torque_scale > 0:
        torque_scale = 1.0
    t1, t2 = _tangent_basis(n)
    ang = 2 * np.pi * np.arange(n_edges) / n_edges
    mu_c = np.broadcast_to(mu_arr, (len(p),))[:, None, None]
    f = (n[:, None, :] + mu_c * (np.cos(ang)[None, :, None] * t1[:, None, :]
                                 + np.sin(ang)[None, :, None] * t2[:, None, :]))  # (N, E, 3)
    tau = np.cross(r[:, None, :], f) / torque_scale
    return np.concatenate([f, tau], axis=2).reshape(-1, 6)


def q1(points, normals, mu, center, torque_scale: float | None = None, n_edges: int = 8) -> float:
    """Ferrari-Canny Q1 of a grasp (see the module docstring); normals point into the object.

    ``mu`` is one friction coefficient, or one per contact (as MuJoCo reports them).
    """
    return wrench_q1(contact_wrenches(points, normals, mu, center, torque_scale, n_edges))[0]


def wrench_q1(w: np.ndarray, n_facets: int = 0) -> tuple[float, np.ndarray | None]:
    """Q1 of edge wrenches ``w`` (M, 6) (:func:`contact_wrenches`): the hull step of :func:`q1`,
    which is ``wrench_q1(contact_wrenches(...))[0]``. With ``n_facets`` > 0 also the unit normals
    (up to ``n_facets``, nearest first) of the hull facets nearest the origin, for the static
    planner's upper bounds on later hulls (:mod:`dyngrasp.plan.baselines`); else None. Both are
    None when there is no hull (fewer than 7 wrenches, or a degenerate set)."""
    if len(w) < 7:
        return 0.0, None
    try:
        hull = ConvexHull(w)
    except (QhullError, ValueError):
        return 0.0, None  # coplanar or otherwise degenerate wrench set: no 6-D volume
    offsets = hull.equations[:, -1]  # facet planes: normal . x + offset <= 0 inside
    facets = None
    if n_facets > 0:
        near = np.argsort(offsets)[::-1][:n_facets]  # largest offset = nearest facet
        facets = hull.equations[near, :-1]
    if np.any(offsets >= -1e-12):
        return 0.0, facets  # the origin is on or outside the hull: not force-closure
    return float(-offsets.max()), facets


def object_radius(obj) -> float:
    """An object's largest distance from its centre of mass to its surface [m]: the torque
    scale of Q1 (``obj``: a :class:`dyngrasp.sim.objects.ObjectModel`; the distance is the same in
    any pose)."""
    return float(np.linalg.norm(np.asarray(obj.mesh.vertices) - np.asarray(obj.com), axis=1).max())


def mujoco_contacts(model, data, object_body: str = "object", exclude_geoms=("table",)):
    """Object-hand contacts of a simulated state: (points (N, 3), inward normals (N, 3), mu (N,)).

    Contacts with ``exclude_geoms`` (the table) are left out. MuJoCo's contact frame normal
    points from geom1 to geom2; it is flipped where needed so that it points into the object.
    """
    ob = model.body(object_body).id
    excl = {model.geom(g).id for g in exclude_geoms}
    pts, nrm, mus = [], [], []
    for c in data.contact[:data.ncon]:
        g1, g2 = int(c.geom1), int(c.geom2)
        if g1 in excl or g2 in excl:
            continue
        b1, b2 = model.geom_bodyid[g1], model.geom_bodyid[g2]
        if (b1 == ob) == (b2 == ob):
            continue  # not an object contact, or the object with itself
        n = np.array(c.frame[:3], float)  # from geom1 to geom2
        if b1 == ob:
            n = -n  # geom1 is the object: the normal must point into it
        pts.append(np.array(c.pos, float))
        nrm.append(n)
        mus.append(float(c.friction[0]))
    if not pts:
        return np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0)
    return np.array(pts), np.array(nrm), np.array(mus)
