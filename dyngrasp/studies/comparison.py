"""Q1 of dynamic against static grasps (paper 4.3, Figure 9, Table 3's Q1 column).

The paper's argument: a triangular prism lying on the table offers a static planner only its
two inclined faces (the third rests on the table), whose inward normals point 30 degrees below
the horizontal; lifting needs friction cones wider than 30 degrees, so static analysis finds no
force-closure grasp for mu < tan(30 deg) = sqrt(3)/3. The dynamic grasp slides fingertips under
the object while closing, so after the lift it also holds the face that rested on the table.

* :func:`inclined_face_q1` -- the analytic case: contacts on the two inclined faces only;
* :func:`prism_trials` -- our planner (and the static baseline) on placements of the prism,
  executed dynamically, with Q1 and the share of contacts on the resting face after the lift;
* :func:`q1_metrics` -- Q1 of ours and of the static baseline over the evaluation trials.
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pandas as pd

from dyngrasp.sim import quality
from dyngrasp.infra.progress import bar as progress_bar
from dyngrasp.infra.rng import PLAN, PUSH, stream
from dyngrasp.datasets.dataset import physics_state
from dyngrasp.sim.episode.cpu import run_episode
from dyngrasp.sim.scene import random_placement
from dyngrasp.sim.episode.recorders import LastOnly, Q1AfterLift
from dyngrasp.evaluate.evaluation import EvalConfig, mean_interval, observed_scene, planners, static_planner
from dyngrasp.plan.planner import PlanningError
from dyngrasp.studies.probes import heatmap_prism

ARROW_RGBA, ARROW_WIDTH = (1.0, 0.05, 0.05, 1.0), 0.003  # contact normals in the Figure 9 renders
TAN30 = math.tan(math.radians(30.0))  # sqrt(3)/3: the friction needed on the inclined faces


def inclined_face_contacts(side: float, length: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Four contacts at mid-height of the two inclined faces of an equilateral prism lying on a
    rectangular face (axis along y, base on z = 0), two per face at +-length/4; inward normals.
    Returns (points, normals, centre of mass)."""
    h = side * math.sqrt(3) / 2
    pts, nrm = [], []
    for sx in (-1.0, 1.0):
        # the face from (sx * side / 2, 0) to (0, h): its mid-point, outward normal (sx cos30, sin30)
        mid = np.array([sx * side / 4, h / 2])
        out = np.array([sx * math.cos(math.radians(30)), math.sin(math.radians(30))])
        for y in (-length / 4, length / 4):
            pts.append([mid[0], y, mid[1]])
            nrm.append([-out[0], 0.0, -out[1]])
    return np.array(pts), np.array(nrm), np.array([0.0, 0.0, h / 3])


def inclined_face_q1(mus, side: float = 0.05, length: float = 0.10) -> pd.DataFrame:
    """Q1 of the four inclined-face contacts as a function of mu (0 below tan 30 deg)."""
    p, n, c = inclined_face_contacts(side, length)
    r = float(np.linalg.norm(np.array([side / 2, length / 2, -side * math.sqrt(3) / 6])))
    return pd.DataFrame({"mu": list(mus), "q1": [quality.q1(p, n, float(m), c, torque_scale=r) for m in mus]})


def prism_scene(cfg: EvalConfig, seed: int, t: int):
    """Placement ``t`` of the Figure 9 prism: (object, scene, data, depth image)."""
    obj, yaw0 = heatmap_prism(0.0)
    xy, dyaw = random_placement(stream(seed, t), cfg.gen.workspace_half)
    return (obj, *observed_scene(obj, xy, yaw0 + dyaw, cfg))


def prism_trials(cfg: EvalConfig, n: int, seed: int, static: bool = True, progress: bool = True) -> pd.DataFrame:
    """Ours (and the static baseline) on ``n`` random placements of the Figure 9 prism."""
    cfg = replace(cfg, methods=("ours", "static"))  # the planners needed here, no others
    rows = []
    for t in progress_bar(range(n), desc="prism trials", progress=progress):
        obj, sc, d, depth = prism_scene(cfg, seed, t)
        state = physics_state(sc, d)
        radius = quality.object_radius(obj)
        methods = ("ours", "static") if static else ("ours",)
        for method in methods:
            rng = stream(seed, t, PLAN, methods.index(method))
            row = {"trial": t, "method": method}
            try:
                if method == "ours":
                    p = planners(cfg)["ours"].plan(depth, rng)
                    g, u, c, static_q1 = p.gesture, p.action, p.centroid, math.nan
                else:
                    sp = static_planner(sc, state, obj, cfg).plan(rng)
                    g, u, c, static_q1 = sp.gesture, sp.action, sp.centroid, sp.q1
            except PlanningError as exc:
                rows.append({**row, "success": False, "failure": "planning_failed", "detail": str(exc)})
                continue
            rec = Q1AfterLift(radius)
            r = run_episode(sc, state, c, g, u, stream(seed, t, PUSH), cfg.episode,
                            recorder=LastOnly(rec))
            rows.append({**row, "gesture": g, "success": bool(r.success), "failure": r.failure,
                         "q1_after_lift": rec.q1() if r.lifted else 0.0, "static_q1": static_q1,
                         "n_contacts_after_lift": len(rec.contacts[0]) if r.lifted else 0,
                         "resting_face_contacts": rec.resting_face_fraction() if r.lifted else 0.0,
                         **{f"u_{k}": float(v) for k, v in zip("x y z psi theta phi q".split(), u)}})
    return pd.DataFrame(rows)


def q1_metrics(trials: pd.DataFrame) -> dict:
    """Mean Q1 of ours (contacts after the lift; 0 when not held) and of the static baseline, both
    planned (its quasi-static Q1) and executed (its contacts after the lift, like ours), on the same
    evaluation objects and placements; ``{set}_q1_n`` is [ours, static] trials."""
    out = {}
    ours = trials[trials["method"] == "ours"]
    st = trials[trials["method"] == "static"]

    def mean(s):
        return float(s.mean()) if len(s) else math.nan

    out["q1_ours_mean"] = mean(ours["q1_after_lift"])
    out["q1_ours_mean_successful"] = mean(ours.loc[ours["success"], "q1_after_lift"])
    out["ours_success_rate"] = mean(ours["success"].astype(float))
    out["n_trials"] = int(len(ours))
    if len(st):
        out["q1_static_mean"] = mean(st["static_q1"])
        out["static_force_closure_rate"] = mean(st["static_force_closure"].astype(float))
        out["q1_static_after_lift_mean"] = mean(st["q1_after_lift"])
        out["static_success_rate"] = mean(st["success"].astype(float))
    for which in ("unseen", "ycb", "thin"):
        o = ours[ours["test_set"] == which]
        out[f"{which}_q1_ours_mean"] = mean(o["q1_after_lift"])
        out[f"{which}_q1_ours_ci95"] = mean_interval(o["q1_after_lift"])
        if len(st):
            s = st[st["test_set"] == which]
            out[f"{which}_q1_static_mean"] = mean(s["static_q1"])
            out[f"{which}_q1_static_ci95"] = mean_interval(s["static_q1"])
            # executed like ours: the static plan's contacts after the lift (0 when not held)
            out[f"{which}_q1_static_executed_mean"] = mean(s["q1_after_lift"])
            out[f"{which}_q1_static_executed_ci95"] = mean_interval(s["q1_after_lift"])
            out[f"{which}_q1_n"] = [int(len(o)), int(len(s))]
            out[f"{which}_static_force_closure_rate"] = mean(s["static_force_closure"].astype(float))
    if "resting_face_contacts" in ours:
        held = ours[ours["q1_after_lift"].notna() & (ours["n_contacts_after_lift"] > 0)]
        out["ours_resting_face_contact_fraction"] = mean(held["resting_face_contacts"])
    return out


def _contact_arrows(points, normals, length: float = 0.03):
    """Arrows along the inward contact normals, ending at the contact points."""
    p = np.asarray(points, float).reshape(-1, 3)
    n = np.asarray(normals, float).reshape(-1, 3)
    return p - length * n, p


def render_prism_trial(cfg: EvalConfig, seed: int, t: int, method: str, size=(300, 400),
                       distance: float = 0.3, azimuth: float = 150.0, elevation: float = -10.0):
    """Image of prism trial ``t`` of ``method`` with its contacts and inward normals drawn.

    ``static``: the hand at the planned pose with the fingers closed kinematically (what the
    static analysis scores); ``ours``: the executed grasp at the end of the hold after the lift.
    Returns (image, Q1, number of contacts, the friction coefficients Q1 used per contact).
    """
    import mujoco

    from dyngrasp.plan.baselines import kinematic_state
    from dyngrasp.sim.render import ColorRenderer, free_camera

    cfg = replace(cfg, methods=("ours", "static"))
    obj, sc, d, depth = prism_scene(cfg, seed, t)
    state = physics_state(sc, d)
    methods = ("ours", "static")
    rng = stream(seed, t, PLAN, methods.index(method))
    rr = ColorRenderer(sc.model, *size)
    try:
        if method == "static":
            plan = static_planner(sc, state, obj, cfg).plan(rng)
            dk = kinematic_state(sc, state, plan)
            p, n, _ = plan.contacts
            cam = free_camera(dk.body("object").xipos, distance, azimuth, elevation)
            img = rr.render(dk, cam, arrows=(*_contact_arrows(p, n), ARROW_RGBA, ARROW_WIDTH))
            return img, plan.q1, len(p), np.asarray(plan.mu_q1, float)
        p = planners(cfg)["ours"].plan(depth, rng)
        rec = Q1AfterLift(quality.object_radius(obj))
        shot = {}

        def recorder(phase, m, dd):  # the contacts after the lift, and the picture of them
            rec(phase, m, dd)
            cam = free_camera(dd.body("object").xipos, distance, azimuth, elevation)
            shot["img"] = rr.render(dd, cam, arrows=(*_contact_arrows(*rec.contacts[:2]), ARROW_RGBA, ARROW_WIDTH))

        run_episode(sc, state, p.centroid, p.gesture, p.action, stream(seed, t, PUSH), cfg.episode,
                    recorder=LastOnly(recorder))
        if "img" not in shot:  # never lifted: show the end of the closing instead
            d2 = mujoco.MjData(sc.model)
            mujoco.mj_setState(sc.model, d2, state, mujoco.mjtState.mjSTATE_PHYSICS)
            mujoco.mj_forward(sc.model, d2)
            cam = free_camera(d2.body("object").xipos, distance, azimuth, elevation)
            return rr.render(d2, cam), 0.0, 0, np.zeros(0)
        mus = np.asarray(rec.contacts[2], float) if len(rec.contacts) > 2 else np.zeros(0)
        return shot["img"], rec.q1(), len(rec.contacts[0]), mus
    finally:
        rr.close()
