"""Measured acceptance of the hand, the arm and the episode (the ``hand`` stage).

* :func:`preshape_geometry`: where the thumb stands against the fingers and the grasp reference
  point at q = 0 (opposition, aperture) and at mid closure, per gesture, in the hand frame.
* :func:`plausible_trials`: grasps near the perceived centroid (x, y, z within 1 cm, theta
  0.2-0.4, |dphi| <= 0.3, q 0.5-1) on medium training shapes and on the YCB development objects
  (the 28 outside test50; never the test set).
* :func:`label_agreement`: the dataset's fast episode settings against slow reference settings
  (half the timestep, slower phases, more pushes, no early exit) on the same grasps.
* :func:`card_trials`: sampled actions on random 1-2 mm cards, each card tried with many
  actions (the best-of-sampled success per placement) and every success re-run at half the
  timestep (the card result must not depend on the timestep).
* :func:`timestep_agreement`: the same grasps at the timestep and at half of it, per size class, and
  at the timestep with the placement moved 0.1 mm (the grasps' own sensitivity).
* :func:`closing_sequence`: fingers first against thumb first, on the same plausible grasps.
* :func:`pinch_geometry`: where the precision gesture's index and thumb pads face each other.
* :func:`pinch_force`: how hard the precision pinch holds a small object after the lift, against
  the normal force that friction needs to hold the pushes.
* :func:`reach_geometry`, :func:`test50_reach`: the test objects' resting footprints against the
  hand's open span, and whether any sampled action lifts and holds each of them.
* :func:`gesture_gallery`, :func:`gallery_frames`, :func:`save_gallery`: the paper's Figure 2,
  each gesture on a box, a sphere and a cylinder (:data:`GALLERY_OBJECTS`), rendered held.

All draws are seeded per item (``default_rng([seed, i, ...])``): results do not depend on the
number of workers. SI units.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import mujoco
import numpy as np
import pandas as pd

from dyngrasp.sim import episode, gestures, hand, objects, testsets
from dyngrasp.datasets.dataset import GenConfig
from dyngrasp.infra.checks import check_count
from dyngrasp.infra.parallel import pmap
from dyngrasp.infra.metrics import wilson_interval
from dyngrasp.infra.rng import AGREEMENT_ACTION, AGREEMENT_PUSH, PUSH, grasp_key, stream
from dyngrasp.studies.probes import CARD_SIZES
from dyngrasp.datasets.dataset import place
from dyngrasp.sim.render import px_per_m as render_px_per_m
from dyngrasp.sim.scene import build_scene, set_wrist_pose
from dyngrasp.sim.scene import random_placement
from dyngrasp.sim import actions
from dyngrasp.sim.episode import schedule as sch

PLAUSIBLE = {"xyz": 0.01, "theta": (0.2, 0.4), "dphi": 0.3, "q": (0.5, 1.0)}
"""The plausible-action box: offsets within 1 cm, theta 0.2-0.4 rad, |dphi| <= 0.3 rad, q 0.5-1."""
MEDIUM_TYPES = ("box", "cylinder", "sphere", "prism", "capsule", "ellipsoid")
"""Training types of the plausible-action check (cards are measured on their own)."""


# --------------------------------------------------------------------------- geometry

def _local(d, hand_id, p):
    R = d.xmat[hand_id].reshape(3, 3)
    return R.T @ (np.asarray(p) - d.xpos[hand_id])


def closed_in_free_air(sc, gesture: str, q: float, settle_s: float) -> mujoco.MjData:
    """The hand of the empty scene ``sc`` held in free air 0.3 m up, pre-shaped like an episode,
    driven to ``q`` of ``gesture`` and left to settle for ``settle_s``."""
    m = sc.model
    d = sc.new_data()
    set_wrist_pose(m, d, [0.0, 0.0, 0.3], teleport=True)
    episode.preshape(m, d, gesture)
    hand.apply_controls(m, d, hand.gesture_controls(m, gesture, float(q)))
    for _ in range(int(round(settle_s / m.opt.timestep))):
        mujoco.mj_step(m, d)
    return d


def preshape_geometry(qs=(0.0, 0.5), settle_s: float = 1.0) -> pd.DataFrame:
    """Fingertip, thumb-tip and grasp-centre positions (hand frame, m) per gesture and q.

    The hand is held in free air, pre-shaped like an episode, then driven to ``q`` and left to
    settle. Columns: ``thumb_tip_below_fingertips_m`` (how far the thumb tip is below the mean
    of the index and middle tips, along -z), ``aperture_m`` (thumb tip to the midpoint of the
    index and middle tips), ``thumb_behind_center_m`` (grasp centre x minus thumb tip x: the
    thumb stands on the wrist side of the grasp point when positive), ``fingers_beyond_center_m``
    (index/middle tips' x minus the grasp centre's) and ``opposed`` (both positive: the grasp
    point lies between thumb and fingers along the hand's x axis).
    """
    sc = build_scene(None)
    m = sc.model
    hid = m.body("hand").id
    gc = hand.grasp_center_local()
    rows = []
    for g in gestures.GESTURES:
        for q in qs:
            d = closed_in_free_air(sc, g, q, settle_s)
            tips = {s: _local(d, hid, d.site(f"{s}_tip").xpos) for s in ("index", "middle", "thumb")}
            fingers = 0.5 * (tips["index"] + tips["middle"])
            rows.append({
                "gesture": g, "q": float(q),
                "thumb_tip_x_m": tips["thumb"][0], "thumb_tip_y_m": tips["thumb"][1], "thumb_tip_z_m": tips["thumb"][2],
                "fingertips_x_m": fingers[0], "fingertips_z_m": fingers[2],
                "thumb_tip_below_fingertips_m": float(fingers[2] - tips["thumb"][2]),
                "aperture_m": float(np.linalg.norm(tips["thumb"] - fingers)),
                "thumb_behind_center_m": float(gc[0] - tips["thumb"][0]),
                "fingers_beyond_center_m": float(fingers[0] - gc[0]),
                "thumb_below_center_m": float(gc[2] - tips["thumb"][2]),
            })
    df = pd.DataFrame(rows)
    df["opposed"] = (df.thumb_behind_center_m > 0) & (df.fingers_beyond_center_m > 0)
    return df


def mid_closure_center(geometry: pd.DataFrame) -> np.ndarray:
    """Midpoint of the thumb tip and the index/middle tips at q = 0.5, averaged over gestures
    (hand frame, m): the geometric centre the grasp reference point stands for."""
    g = geometry[np.isclose(geometry.q, 0.5)]
    x = 0.5 * (g.thumb_tip_x_m + g.fingertips_x_m)
    z = 0.5 * (g.thumb_tip_z_m + g.fingertips_z_m)
    return np.array([float(x.mean()), float(g.thumb_tip_y_m.mean()), float(z.mean())])


# --------------------------------------------------------------------------- episodes

def plausible_action(rng: np.random.Generator, phi0: float) -> np.ndarray:
    """One action of the plausible box around the perceived centroid and phi0."""
    r = PLAUSIBLE["xyz"]
    return np.array([*rng.uniform(-r, r, 3), rng.uniform(-0.2, 0.2), rng.uniform(*PLAUSIBLE["theta"]),
                     phi0 + rng.uniform(-PLAUSIBLE["dphi"], PLAUSIBLE["dphi"]), rng.uniform(*PLAUSIBLE["q"])])


def _medium_ranges(cfg: GenConfig) -> dict:
    """The middle half of every training size range."""
    out = {}
    for kind, ranges in cfg.size_ranges.items():
        out[kind] = {k: (lo + 0.25 * (hi - lo), hi - 0.25 * (hi - lo)) for k, (lo, hi) in ranges.items()}
    return out


def _run(p, action, rng, cfg: GenConfig, ep=None, rnd=None):
    return episode.run_episode(p.scene, p.state, p.centroid, p.gesture, action, rng, ep or cfg.episode,
                               rnd or episode.Randomization())


def hand_object_contacts(model: mujoco.MjModel, data: mujoco.MjData):
    """The contacts between a hand body and the object: ``(contact, hand body id, force)`` each,
    the force (6,) in the contact frame (normal first) as ``mj_contactForce`` gives it, on geom2
    from geom1."""
    ob = model.body("object").id
    for i in range(data.ncon):
        c = data.contact[i]
        b1, b2 = model.geom_bodyid[c.geom1], model.geom_bodyid[c.geom2]
        if ob not in (b1, b2):
            continue
        other = b2 if b1 == ob else b1
        if not episode.is_hand_body(model, other):
            continue
        f6 = np.zeros(6)
        mujoco.mj_contactForce(model, data, i, f6)
        yield c, int(other), f6


def hand_force_on_object(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """Net contact force (N, world frame) the hand exerts on the object."""
    ob = model.body("object").id
    total = np.zeros(3)
    for c, _, f6 in hand_object_contacts(model, data):
        f = c.frame.reshape(3, 3).T @ f6[:3]  # contact frame -> world: force on geom2 from geom1
        total += f if model.geom_bodyid[c.geom2] == ob else -f
    return total


class ClosingForce:
    """Episode recorder: the hand's net vertical force on the object at the end of the grasp
    (phase ``hold``, before the lift), in units of the object's weight (negative: pressing it
    down onto the table), and which hand body touched the object first, in which phase."""

    def __init__(self):
        self.value = float("nan")
        self.first_touch = ("", "")  # (phase, body name)

    def __call__(self, phase, m, d):
        if phase == sch.HOLD:
            w = float(m.body_subtreemass[m.body("object").id]) * 9.81
            self.value = float(hand_force_on_object(m, d)[2]) / w
        if not self.first_touch[0]:
            ob = m.body("object").id
            for i in range(d.ncon):
                b1, b2 = m.geom_bodyid[d.contact[i].geom1], m.geom_bodyid[d.contact[i].geom2]
                if ob in (b1, b2):
                    other = b2 if b1 == ob else b1
                    if episode.is_hand_body(m, other):
                        self.first_touch = (phase, m.body(other).name)
                        break


def _plausible_object(args):
    cfg, source, i, per_object, seed = args
    rng = stream(seed, i)
    if source == "shape":
        kind = MEDIUM_TYPES[i % len(MEDIUM_TYPES)]
        obj = objects.random_training_object(rng, kind=kind, density=cfg.density, ranges=_medium_ranges(cfg))
        name = kind
    else:
        obj = objects.load_ycb(source, rng=rng)
        name = source
    xy, yaw = random_placement(rng, cfg.workspace_half)
    p = place(obj, xy, yaw, cfg)
    out = []
    for j in range(per_object):
        g = stream(seed, i, grasp_key(j))
        u = plausible_action(g, p.phi0)
        rec = ClosingForce()
        r = episode.run_episode(p.scene, p.state, p.centroid, p.gesture, u, g, cfg.episode,
                                episode.Randomization.draw(g, cfg.randomization), recorder=rec)
        out.append({"set": "training" if source == "shape" else "ycb_dev", "object": name, "i": i, "grasp": j,
                    "gesture": p.gesture, "success": r.success, "failure": r.failure,
                    "closing_force_z_over_weight": rec.value, "first_touch_phase": rec.first_touch[0],
                    "first_touch_body": rec.first_touch[1],
                    **dict(zip(actions.ACTION_NAMES, u))})
    return out


def plausible_trials(cfg: GenConfig, n_shapes: int, n_ycb: int, per_object: int, seed: int,
                     n_workers: int = 0, progress: bool = True) -> pd.DataFrame:
    """Plausible actions on ``n_shapes`` medium training shapes and the first ``n_ycb`` YCB
    development objects, ``per_object`` grasps each."""
    ycb = objects.ycb_development()[:n_ycb]
    jobs = [(cfg, "shape", i, per_object, seed) for i in range(n_shapes)]
    jobs += [(cfg, name, n_shapes + k, per_object, seed) for k, name in enumerate(ycb)]
    rows = pmap(_plausible_object, jobs, n_workers, desc="plausible grasps", progress=progress)
    return pd.DataFrame([r for o in rows for r in o])


def reference_config(fast: episode.EpisodeConfig) -> episode.EpisodeConfig:
    """The slow reference settings: half the timestep, the reference phases and pushes."""
    return dataclasses.replace(episode.REFERENCE_CONFIG, timestep=fast.timestep / 2,
                               push_force_max=fast.push_force_max, lift_height=fast.lift_height,
                               penetration_tol=fast.penetration_tol)


def _agreement_item(args):
    cfg, i, seed = args
    rng = stream(seed, i)
    obj = objects.random_training_object(rng, density=cfg.density, ranges=cfg.size_ranges)
    xy, yaw = random_placement(rng, cfg.workspace_half)
    g = stream(seed, i, AGREEMENT_ACTION)
    # half sampled actions, half plausible ones (where grasps often succeed: a check that can fail)
    fast_p = place(obj, xy, yaw, cfg)
    u = cfg.action_space.sample(g, fast_p.phi0) if i % 2 else plausible_action(g, fast_p.phi0)
    a = _run(fast_p, u, stream(seed, i, AGREEMENT_PUSH), cfg)
    slow_ep = reference_config(cfg.episode)
    slow_p = place(obj, xy, yaw, dataclasses.replace(cfg, episode=slow_ep))
    b = _run(slow_p, u, stream(seed, i, AGREEMENT_PUSH), cfg, ep=slow_ep)
    return {"i": i, "kind": obj.kind, "fast_success": a.success, "slow_success": b.success,
            "fast_Q": a.Q, "slow_Q": b.Q, "fast_failure": a.failure, "slow_failure": b.failure}


def label_agreement(cfg: GenConfig, n: int, seed: int, n_workers: int = 0, progress: bool = True) -> pd.DataFrame:
    """``n`` grasps labelled with the dataset's settings and with :func:`reference_config`."""
    return pd.DataFrame(pmap(_agreement_item, [(cfg, i, seed) for i in range(n)], n_workers,
                             desc="label agreement", progress=progress))


# --------------------------------------------------------------------------- closing sequence

def _closing_item(args):
    cfg, i, seed = args
    rng = stream(seed, i)
    kind = MEDIUM_TYPES[i % len(MEDIUM_TYPES)]
    obj = objects.random_training_object(rng, kind=kind, density=cfg.density, ranges=_medium_ranges(cfg))
    xy, yaw = random_placement(rng, cfg.workspace_half)
    p = place(obj, xy, yaw, cfg)
    out = []
    for k, gesture in enumerate(gestures.GESTURES):
        u = plausible_action(stream(seed, i, grasp_key(k)), p.phi0)
        for closing in sch.CLOSING_SEQUENCES:
            ep = dataclasses.replace(cfg.episode, closing=closing)
            r = episode.run_episode(p.scene, p.state, p.centroid, gesture, u, stream(seed, i, grasp_key(k), PUSH), ep)
            out.append({"i": i, "object": kind, "gesture": gesture, "rule_gesture": p.gesture, "closing": closing,
                        "success": r.success, "failure": r.failure})
    return out


def closing_sequence(cfg: GenConfig, n_shapes: int, seed: int, n_workers: int = 0,
                     progress: bool = True) -> pd.DataFrame:
    """The closing sequence as a measured choice: on each of ``n_shapes`` medium training shapes (the
    development data, never a test object) one plausible action per gesture, executed with every
    sequence of :data:`~dyngrasp.sim.episode.schedule.CLOSING_SEQUENCES` (same action, same pushes)."""
    rows = pmap(_closing_item, [(cfg, i, seed) for i in range(n_shapes)], n_workers,
                desc="closing sequences", progress=progress)
    return pd.DataFrame([r for o in rows for r in o])


def closing_summary(df: pd.DataFrame) -> dict:
    """Success per closing sequence (overall and per gesture) with n and a 95 % Wilson interval."""
    out = {}
    for c, g in df.groupby("closing"):
        out[c] = {"success": float(g.success.mean()), "n": int(len(g)),
                  "ci95": [round(v, 4) for v in wilson_interval(int(g.success.sum()), len(g))],
                  "by_gesture": {k: float(v) for k, v in g.groupby("gesture").success.mean().items()}}
    return out


# --------------------------------------------------------------------------- timestep convergence

SIZE_CLASSES = ("small", "medium", "large", "thin")
"""Size classes of the timestep check: thin (smallest extent <= 3 mm: cards), small (largest extent
<= 3 cm), large (largest extent >= 10 cm), medium (the rest)."""


def size_class(extents) -> str:
    """The size class (:data:`SIZE_CLASSES`) of an object with these extents (m)."""
    e = sorted(float(v) for v in extents)
    if e[0] <= 0.003:
        return "thin"
    if e[-1] <= 0.03:
        return "small"
    return "large" if e[-1] >= 0.10 else "medium"


def _class_object(cls: str, rng: np.random.Generator, cfg: GenConfig) -> objects.ObjectModel:
    """A random training shape of size class ``cls`` (redrawn until it is of the class)."""
    small = {"box": {"x": (0.012, 0.03), "y": (0.012, 0.03), "z": (0.012, 0.03)},
             "sphere": {"radius": (0.006, 0.015)}, "cylinder": {"radius": (0.006, 0.015), "length": (0.012, 0.03)}}
    if cls == "thin":
        params = objects.sample_params("card", rng, {"card": {**CARD_SIZES, "thickness": (0.001, 0.003)}})
        return objects.make_shape("card", params, rng, density=float(rng.uniform(700, 1200)))
    if cls == "small":
        kind = ("box", "sphere", "cylinder")[int(rng.integers(3))]
        return objects.make_shape(kind, objects.sample_params(kind, rng, small), rng,
                                  density=float(rng.uniform(*cfg.density)))
    for _ in range(200):
        obj = objects.random_training_object(rng, kind=MEDIUM_TYPES[int(rng.integers(len(MEDIUM_TYPES)))],
                                             density=cfg.density, ranges=cfg.size_ranges)
        if size_class(obj.extents) == cls:
            return obj
    raise RuntimeError(f"no training shape of size class {cls!r} in 200 draws")


SHIFT_M = 1e-4  # the sensitivity check's shift of the placement (x, metres): far below what the camera resolves


def _timestep_item(args):
    cfg, cls, i, seed = args
    rng = stream(seed, SIZE_CLASSES.index(cls), i)
    obj = _class_object(cls, rng, cfg)
    xy, yaw = random_placement(rng, cfg.workspace_half)
    out = {"class": cls, "i": i, "kind": obj.kind}
    runs = (("dt", cfg.episode.timestep, 0.0), ("half_dt", cfg.episode.timestep / 2, 0.0),
            ("shifted", cfg.episode.timestep, SHIFT_M))
    for tag, dt, shift in runs:
        ep = dataclasses.replace(cfg.episode, timestep=dt)
        c = dataclasses.replace(cfg, episode=ep)
        p = place(obj, (xy[0] + shift, xy[1]), yaw, c)
        g = stream(seed, SIZE_CLASSES.index(cls), i, AGREEMENT_ACTION)
        u = plausible_action(g, p.phi0) if i % 2 == 0 else cfg.action_space.sample(g, p.phi0)
        r = _run(p, u, stream(seed, SIZE_CLASSES.index(cls), i, AGREEMENT_PUSH), c, ep=ep)
        out.update({f"{tag}_success": r.success, f"{tag}_failure": r.failure, f"{tag}_wall_s": r.wall_time_s})
    return out


def timestep_agreement(cfg: GenConfig, per_class: int, seed: int, n_workers: int = 0,
                       progress: bool = True) -> pd.DataFrame:
    """The same grasps (object, placement, action, pushes; half plausible, half sampled in the paper's
    space) labelled at the episode's timestep and at half of it, ``per_class`` per size class: a label
    that changes when the timestep halves is not a result. Each grasp is also labelled a third time at
    the timestep with the whole placement moved by :data:`SHIFT_M` along x (the action is relative to
    the perceived centroid, so it moves with the object): how often a label changes under a change
    that no sensor could see is the sensitivity of the grasps themselves, the floor below which no
    integrator setting can bring the label changes at half the timestep."""
    jobs = [(cfg, cls, i, seed) for cls in SIZE_CLASSES for i in range(per_class)]
    return pd.DataFrame(pmap(_timestep_item, jobs, n_workers, desc="timestep agreement", progress=progress))


def timestep_summary(df: pd.DataFrame) -> dict:
    """Per size class: agreement of the labels at dt and dt/2 with its 95 % Wilson interval and the
    number of labels that changed, successes at each, n, and the agreement of the labels at dt with
    those of the shifted placement (the grasps' own sensitivity, when ``df`` has it; results only:
    the wall-time cost of the half timestep is a timing, :func:`timestep_cost`)."""
    out = {}
    for cls in SIZE_CLASSES:
        g = df[df["class"] == cls]
        if not len(g):
            continue
        half = g.dt_success != g.half_dt_success
        n, kept = int(len(g)), int((~half).sum())
        out[cls] = {"agreement": float(kept / n), "agreement_ci95": [round(v, 6) for v in wilson_interval(kept, n)],
                    "n": n, "changed_half_dt": int(half.sum()),
                    "successes_dt_half_dt": [int(g.dt_success.sum()), int(g.half_dt_success.sum())]}
        if "shifted_success" in g:
            shift = g.dt_success != g.shifted_success
            b, c = int((half & ~shift).sum()), int((shift & ~half).sum())
            out[cls] |= {"shifted_agreement": float((~shift).mean()), "changed_shifted": int(shift.sum()),
                         "changed_half_dt_only": b, "changed_shifted_only": c, "sign_test_p": sign_test_p(b, c)}
    return out


def sign_test_p(b: int, c: int) -> float:
    """One-sided exact sign test on paired labels (``scipy.stats.binomtest``): the probability of at
    least ``b`` of the ``b + c`` grasps whose label changes under exactly one of two perturbations
    changing under the first, if each were as likely to change under either (1.0 when none differs)."""
    from scipy.stats import binomtest

    return float(binomtest(b, b + c, alternative="greater").pvalue) if b + c else 1.0


def sensitivity_sentence(summary: dict, alpha: float = 0.05) -> str:
    """One sentence from :func:`timestep_summary`: per class, whether the labels changed at half the
    timestep no more often than under the shifted placement (the changes are within the grasps' own
    sensitivity), more often by a sign test at ``alpha`` on the grasps that change under one and not
    the other (the labels depend on the timestep beyond it), or more often by too few grasps to tell."""
    groups = {"within": [], "beyond": [], "unresolved": []}
    for cls, v in summary.items():
        if "shifted_agreement" not in v:
            continue
        half, shift = v["changed_half_dt"], v["changed_shifted"]
        text = f"{cls} ({half} vs {shift} of {v['n']} labels changed"
        if half <= shift:
            groups["within"].append(text + ")")
        else:
            p, only = v["sign_test_p"], ""
            if "changed_half_dt_only" in v:
                only = f"; {v['changed_half_dt_only']} vs {v['changed_shifted_only']} under one of the two only"
            groups["beyond" if p < alpha else "unresolved"].append(text + f"{only}; sign test p = {p:.2f})")
    parts = []
    if groups["within"]:
        parts.append("at half the timestep no more labels change than under the shift in " + ", ".join(groups["within"])
                     + ": there the changes are within the sensitivity of the grasps")
    if groups["unresolved"]:
        parts.append("more change at half the timestep in " + ", ".join(groups["unresolved"])
                     + ", too few to tell from the grasps' sensitivity")
    if groups["beyond"]:
        parts.append("more change at half the timestep in " + ", ".join(groups["beyond"])
                     + ": there the labels depend on the timestep beyond the grasps' sensitivity")
    return ("; ".join(parts) + ".") if parts else "no class has the shifted-placement labels."


def timestep_cost(df: pd.DataFrame) -> dict:
    """Per size class: wall time of the half-timestep episodes over that of the same episodes at dt
    (a machine-dependent timing, kept in ``timings/``, not in the result metrics)."""
    return {cls: round(float(g.half_dt_wall_s.sum() / max(g.dt_wall_s.sum(), 1e-9)), 3)
            for cls in SIZE_CLASSES if len(g := df[df["class"] == cls])}


# --------------------------------------------------------------------------- reach of the test objects

def reach_geometry(names, span_m: float) -> pd.DataFrame:
    """Every named YCB object in the resting pose the evaluation uses (the most probable stable pose,
    :func:`dyngrasp.sim.testsets.test_object`): its footprint (the sides of the smallest rectangle
    around it), height and mass, and whether its narrowest footprint side exceeds the hand's open
    span ``span_m`` (then no top grasp of the action space can close around it: a geometric bound,
    whatever the physics)."""
    rows = []
    for name in names:
        obj = objects.load_ycb(name, rng=None)
        _, length, width = objects.min_area_rectangle(obj.mesh.vertices[:, :2])
        rows.append({"object": name, "footprint_long_m": float(length), "footprint_short_m": float(width),
                     "height_m": float(obj.extents[2]), "mass_kg": obj.mass,
                     "exceeds_span": bool(min(length, width) > span_m)})
    return pd.DataFrame(rows)


def _reach_item(args):
    cfg, name, k, n_actions, seed = args
    rng = stream(seed, k)
    obj = testsets.test_object("ycb", testsets.test_set_names("ycb").index(name))
    xy, yaw = random_placement(rng, cfg.workspace_half)
    p = place(obj, xy, yaw, cfg)
    lifted = success = unstable = 0
    by_gesture = {g: 0 for g in gestures.GESTURES}
    for j in range(n_actions):
        g = stream(seed, k, grasp_key(j))
        gesture = gestures.GESTURES[j % len(gestures.GESTURES)]
        u = cfg.action_space.sample(g, p.phi0)
        r = episode.run_episode(p.scene, p.state, p.centroid, gesture, u, g, cfg.episode)
        lifted += bool(r.lifted)
        success += bool(r.success)
        unstable += r.failure == "unstable_simulation"
        by_gesture[gesture] += bool(r.lifted)
    return {"object": name, "actions": n_actions, "lifted_held": lifted, "success": success,
            "unstable_simulation": unstable, **{f"lifted_held_{g}": v for g, v in by_gesture.items()}}


def test50_reach(cfg: GenConfig, n_objects: int, n_actions: int, seed: int, reach: pd.DataFrame,
                 n_workers: int = 0, progress: bool = True) -> pd.DataFrame:
    """Whether any of ``n_actions`` actions sampled in the paper's space C lifts and holds each of the
    first ``n_objects`` test50 objects (its resting pose: :func:`reach_geometry`; one placement;
    the three gestures in turn; nominal physics). A measurement of what the hand can reach, never
    used to choose anything. ``reach`` (:func:`reach_geometry` of the same objects) adds the
    footprint and the geometric bound, so every object that no action holds carries its reason:
    ``span`` (its narrowest footprint side exceeds the open hand) or ``none found``."""
    n_objects = check_count(n_objects, "n_objects", src="test50_reach")
    n_actions = check_count(n_actions, "n_actions", src="test50_reach")
    names = testsets.test_set_names("ycb")[:n_objects]
    jobs = [(cfg, name, k, n_actions, seed) for k, name in enumerate(names)]
    df = pd.DataFrame(pmap(_reach_item, jobs, n_workers, desc="test50 reach", progress=progress))
    df = df.merge(reach, on="object", how="left")
    df["reason"] = np.where(df.lifted_held > 0, "", np.where(df.exceeds_span.fillna(False), "span", "none found"))
    return df


def unstable_count(failures: list[pd.Series], reach50: pd.DataFrame) -> tuple[int, int]:
    """``unstable_simulation`` among all the hand stage's episodes: ``(count, episodes)`` over the
    studies' failure columns ``failures`` and the test50 reach study's episodes (``reach50``,
    counted per object by :func:`test50_reach`)."""
    f = pd.concat(failures) if failures else pd.Series([], dtype=object)
    return (int((f == "unstable_simulation").sum()) + int(reach50["unstable_simulation"].sum()),
            int(len(f)) + int(reach50["actions"].sum()))


def test50_reach_summary(df: pd.DataFrame) -> dict:
    """Objects some sampled action lifts and holds; each exception with its reason."""
    never = df[df.lifted_held == 0]
    return {"n_objects": int(len(df)), "actions_per_object": int(df.actions.max()) if len(df) else 0,
            "lifted_held_objects": int((df.lifted_held > 0).sum()),
            "succeeded_objects": int((df.success > 0).sum()),
            "never_held": {r.object: r.reason for r in never.itertuples()}}


# --------------------------------------------------------------------------- the precision pinch

PINCH_QS = tuple(np.round(np.arange(0.0, 1.0001, 0.05), 2))


def _palmar_direction(m, d, tip_site: str, joint: str) -> np.ndarray:
    """Where the tip moves when ``joint`` flexes a little (the pad's palmar normal), world frame."""
    d2 = mujoco.MjData(m)
    d2.qpos[:] = d.qpos
    mujoco.mj_kinematics(m, d2)
    p0 = d2.site(tip_site).xpos.copy()
    d2.joint(joint).qpos[0] += 1e-3
    mujoco.mj_kinematics(m, d2)
    v = d2.site(tip_site).xpos - p0
    return v / np.linalg.norm(v)


def pinch_geometry(qs=PINCH_QS, settle_s: float = 1.0) -> pd.DataFrame:
    """The precision gesture closed in free air to each ``q``: the index and thumb tips (hand frame,
    m), their gap, and whether the pads face each other. ``index_faces_thumb_deg`` is the angle
    between the index pad's palmar normal (where its tip moves as its distal joint flexes) and the
    direction from the index tip to the thumb tip; ``thumb_faces_index_deg`` the same for the
    thumb. A two-sided pinch needs both small (pads face to face) where the gap is an object's
    size; ``index_pad_up_deg`` is the angle of the index pad's normal from the hand's +z (toward
    the palm: the pad scoops an object up into the hand rather than pressing it on the thumb)."""
    sc = build_scene(None)
    m = sc.model
    hid = m.body("hand").id
    rows = []
    for q in qs:
        d = closed_in_free_air(sc, "precision", q, settle_s)
        R = d.xmat[hid].reshape(3, 3)
        it, tt = d.site("index_tip").xpos.copy(), d.site("thumb_tip").xpos.copy()
        n_i = _palmar_direction(m, d, "index_tip", "index_dip")
        n_t = _palmar_direction(m, d, "thumb_tip", "thumb_ip")
        u = (tt - it) / np.linalg.norm(tt - it)
        rows.append({"q": float(q), "tip_gap_m": float(np.linalg.norm(tt - it)),
                     **{f"index_tip_{a}_m": float(v) for a, v in zip("xyz", R.T @ (it - d.xpos[hid]))},
                     **{f"thumb_tip_{a}_m": float(v) for a, v in zip("xyz", R.T @ (tt - d.xpos[hid]))},
                     "index_faces_thumb_deg": float(np.degrees(np.arccos(np.clip(n_i @ u, -1, 1)))),
                     "thumb_faces_index_deg": float(np.degrees(np.arccos(np.clip(-n_t @ u, -1, 1)))),
                     "index_pad_up_deg": float(np.degrees(np.arccos(np.clip((R.T @ n_i)[2], -1, 1))))})
    return pd.DataFrame(rows)


PAD_FACING_DEG = 45.0
"""Pads "face each other" when each pad's normal is within this angle of the other tip."""


def pinch_summary(df: pd.DataFrame, facing_deg: float = PAD_FACING_DEG) -> dict:
    """Where the precision gesture could pinch: the q range in which the pads face each other and
    the tip gaps there (an object between them must be that size), and where the tips come closest."""
    facing = df[(df.index_faces_thumb_deg <= facing_deg) & (df.thumb_faces_index_deg <= facing_deg)]
    closest = df.loc[df.tip_gap_m.idxmin()]
    return {"facing_deg": facing_deg,
            "facing_q": [float(facing.q.min()), float(facing.q.max())] if len(facing) else [],
            "facing_tip_gap_m": [round(float(facing.tip_gap_m.min()), 4), round(float(facing.tip_gap_m.max()), 4)]
            if len(facing) else [],
            "closest_q": float(closest.q), "closest_tip_gap_m": round(float(closest.tip_gap_m), 4),
            "closest_index_faces_thumb_deg": round(float(closest.index_faces_thumb_deg), 1),
            "closest_index_pad_up_deg": round(float(closest.index_pad_up_deg), 1)}


PINCH_FORCE_QS = (0.6, 0.8, 1.0)
"""Closures of the pinch-force study: where the index first meets a small object, and beyond."""


class PinchForce:
    """Episode recorder: at the end of the hold after the lift, the normal force of each hand body
    on the object (N), the index flexor's force (N) and how far its tendon falls short of the
    servo's target (m)."""

    def __init__(self):
        self.normal_n: dict[str, float] = {}
        self.index_force_n = float("nan")
        self.index_shortfall_m = float("nan")

    def __call__(self, phase, m, d):
        if phase != sch.HOLD_LIFTED:
            return
        normal = {}
        for _, body, f6 in hand_object_contacts(m, d):
            normal[m.body(body).name] = normal.get(m.body(body).name, 0.0) + float(f6[0])
        a = m.actuator("index").id
        self.normal_n = normal
        self.index_force_n = float(d.actuator_force[a])
        self.index_shortfall_m = float(d.ctrl[a] - d.actuator_length[a])


def pad_friction() -> float:
    """The sliding friction coefficient of the index pad (the pads' class in ``hand.xml``)."""
    m = build_scene(None).model
    return float(m.geom_friction[m.geom("index_distal_collision").id][0])


def pinch_point(q: float, settle_s: float = 1.0) -> np.ndarray:
    """Midpoint of the index and thumb tips of the precision gesture closed to ``q`` in free air
    (hand frame, m): where a small object sits in a pinch at that closure."""
    sc = build_scene(None)
    d = closed_in_free_air(sc, "precision", q, settle_s)
    hid = sc.model.body("hand").id
    R = d.xmat[hid].reshape(3, 3)
    mid = 0.5 * (d.site("index_tip").xpos + d.site("thumb_tip").xpos)
    return R.T @ (mid - d.xpos[hid])


def _pinch_item(args):
    cfg, i, refs, seed = args
    rng = stream(seed, i)
    obj = _class_object("small", rng, cfg)
    xy, yaw = random_placement(rng, cfg.workspace_half)
    p = place(obj, xy, yaw, cfg)
    out = []
    for j, q in enumerate(PINCH_FORCE_QS):
        g = stream(seed, i, grasp_key(j))
        phi = p.phi0 + g.uniform(-PLAUSIBLE["dphi"], PLAUSIBLE["dphi"])
        R = actions.hand_orientation(0.0, 0.0, phi)
        # the pinch point of this closure, not the grasp reference point, at the perceived centroid (within 3 mm)
        off = R @ (actions.GRASP_CENTER_LOCAL - refs[j]) + g.uniform(-0.003, 0.003, 3)
        u = np.array([*off, 0.0, 0.0, phi, q])
        rec = PinchForce()
        r = episode.run_episode(p.scene, p.state, p.centroid, "precision", u, g, cfg.episode,
                                episode.Randomization(), recorder=rec)
        digits = sorted(rec.normal_n)
        thumb = sum(v for k, v in rec.normal_n.items() if k.startswith("thumb"))
        out.append({"i": i, "kind": obj.kind, "size_m": float(max(obj.extents)), "mass_kg": float(obj.mass), "q": q,
                    "held_after_lift": bool(rec.normal_n) and r.failure not in ("not_lifted", "dropped_during_lift"),
                    "success": r.success, "failure": r.failure, "bodies": ",".join(digits),
                    "thumb_normal_n": thumb, "fingers_normal_n": sum(rec.normal_n.values()) - thumb,
                    "index_force_n": rec.index_force_n, "index_shortfall_m": rec.index_shortfall_m})
    return out


def pinch_force(cfg: GenConfig, n: int, seed: int, n_workers: int = 0, progress: bool = True) -> pd.DataFrame:
    """The precision pinch of ``n`` random small objects (<= 3 cm) at table level: the pinch point of
    each closure in :data:`PINCH_FORCE_QS` placed at the perceived centroid, the hand level
    (theta 0), nominal physics. Per episode: whether the object was still held after the lift,
    the normal forces of the thumb and of the fingers on it there (N), the index flexor's force
    and its tendon's shortfall, and the outcome after the pushes."""
    check_count(n, "pinch-force objects")
    refs = [pinch_point(q) for q in PINCH_FORCE_QS]
    rows = pmap(_pinch_item, [(cfg, i, refs, seed) for i in range(n)], n_workers, desc="pinch force",
                progress=progress)
    return pd.DataFrame([r for o in rows for r in o])


def _pinch_per_q(df: pd.DataFrame) -> tuple[pd.DataFrame, pd.Series]:
    """The held grasps of a pinch-force study and the normal force per side of each (the smaller of
    the thumb's and the fingers'): the one reading of the squeeze that the summary and the per-q
    table share."""
    held = df[df.held_after_lift]
    return held, np.minimum(held.thumb_normal_n, held.fingers_normal_n)


def pinch_force_summary(df: pd.DataFrame, cfg: GenConfig, pad_friction: float) -> dict:
    """What the pinch holds against the pushes: the median normal force per side of the held
    grasps (the smaller of the thumb's and the fingers'), the normal force two pads of friction
    ``pad_friction`` need to hold the push force's maximum by friction alone
    (``push / (2 mu)``), the index flexor's median force against its limit, and the outcomes
    (per q as in :func:`pinch_force_by_q`, unrounded)."""
    held, side = _pinch_per_q(df)
    need = cfg.episode.push_force_max / (2.0 * pad_friction)
    return {"n": int(len(df)), "n_objects": int(df.i.nunique()), "qs": list(PINCH_FORCE_QS),
            "held_after_lift_fraction": float(df.held_after_lift.mean()),
            "held_after_lift_n": int(len(held)),
            "success_fraction": float(df.success.mean()),
            "success_by_q": {f"{q:g}": float(v) for q, v in df.groupby("q").success.mean().items()},
            "survived_pushes_of_held": float(held.success.mean()) if len(held) else float("nan"),
            "normal_force_per_side_median_n": float(side.median()) if len(held) else float("nan"),
            "normal_force_per_side_by_q_n": {f"{q:g}": float(v) for q, v in side.groupby(held.q).median().items()},
            "normal_force_needed_n": round(need, 4), "pad_friction": pad_friction,
            "push_force_max_n": cfg.episode.push_force_max,
            "index_force_median_n": float(held.index_force_n.median()) if len(held) else float("nan"),
            "index_shortfall_median_m": float(held.index_shortfall_m.median()) if len(held) else float("nan")}


def pinch_force_by_q(df: pd.DataFrame) -> pd.DataFrame:
    """The pinch-force study per closure q: episodes, the fraction held after the lift and the
    fraction that survived the pushes, and over the held grasps the median normal force per
    side (the smaller of the thumb's and the fingers'), index flexor force and tendon shortfall."""
    held, side = _pinch_per_q(df)
    by_q = pd.DataFrame({"episodes": df.groupby("q").size(),
                         "held after the lift": df.groupby("q").held_after_lift.mean().round(3),
                         "normal force per side, held [N] (median)": side.groupby(held.q).median().round(2),
                         "index flexor force, held [N] (median)": held.groupby("q").index_force_n.median().round(1),
                         "index tendon short of target, held [mm] (median)":
                             (1000 * held.groupby("q").index_shortfall_m.median()).round(2),
                         "success (pushes survived)": df.groupby("q").success.mean().round(3)})
    by_q.index.name = "precision q"
    return by_q


def _card(cfg: GenConfig, i: int, seed: int):
    """Card ``i`` of a card study: its parameters, model and placement."""
    rng = stream(seed, i)
    params = objects.sample_params("card", rng, {"card": CARD_SIZES})
    obj = objects.make_shape("card", params, rng, density=float(rng.uniform(700, 1200)), name=f"card_{i}")
    xy, yaw = random_placement(rng, cfg.workspace_half)
    return params, obj, xy, yaw


def _card_item(args):
    cfg, i, n_actions, seed = args
    params, obj, xy, yaw = _card(cfg, i, seed)
    p = place(obj, xy, yaw, cfg)
    half = dataclasses.replace(cfg.episode, timestep=cfg.episode.timestep / 2)
    p_half = None
    out = []
    for j in range(n_actions):
        g = stream(seed, i, grasp_key(j))
        u = cfg.action_space.sample(g, p.phi0)
        r = _run(p, u, stream(seed, i, grasp_key(j), PUSH), cfg)
        row = {"card": i, "action": j, **params, "success": r.success, "failure": r.failure,
               "lifted": bool(r.lift_rise_m > cfg.episode.lifted_min_rise), "half_dt_success": np.nan,
               **dict(zip(actions.ACTION_NAMES, u)), "dphi": float(u[5] - p.phi0)}
        if r.success:  # the same grasp at half the timestep
            if p_half is None:
                p_half = place(obj, xy, yaw, dataclasses.replace(cfg, episode=half))
            rh = _run(p_half, u, stream(seed, i, grasp_key(j), PUSH), cfg, ep=half)
            row["half_dt_success"] = float(rh.success)
        out.append(row)
    return out


def card_trials(cfg: GenConfig, n_cards: int, n_actions: int, seed: int, n_workers: int = 0,
                progress: bool = True) -> pd.DataFrame:
    """``n_actions`` sampled actions (the paper's space) on each of ``n_cards`` 1-2 mm cards."""
    rows = pmap(_card_item, [(cfg, i, n_actions, seed) for i in range(n_cards)], n_workers,
                desc="cards", progress=progress)
    return pd.DataFrame([r for o in rows for r in o])


def card_grasp(cfg: GenConfig, i: int, j: int, seed: int, timestep: float | None = None,
               frames: bool = False, **frame_kw):
    """Re-run grasp ``j`` of card ``i`` of :func:`card_trials` exactly (same card, placement,
    action and pushes), optionally at another ``timestep``. Returns the episode result, and with
    ``frames`` also one rendered frame per phase."""
    from dyngrasp.sim.episode.recorders import record_frames

    if timestep is not None:
        cfg = dataclasses.replace(cfg, episode=dataclasses.replace(cfg.episode, timestep=timestep))
    _, obj, xy, yaw = _card(cfg, i, seed)
    p = place(obj, xy, yaw, cfg)
    u = cfg.action_space.sample(stream(seed, i, grasp_key(j)), p.phi0)
    push_rng = stream(seed, i, grasp_key(j), PUSH)
    if not frames:
        return _run(p, u, push_rng, cfg)
    frame_kw.setdefault("phases", (sch.APPROACH, sch.CLOSE_FINGERS, sch.CLOSE_THUMB, sch.HOLD_LIFTED))
    return record_frames(p, u, push_rng, cfg.episode, episode.Randomization(), **frame_kw)


@dataclass(frozen=True)
class Acceptance:
    """The issue's measured targets for the hand (fractions)."""

    sampled_success: float = 0.20
    sampled_success_per_type: float = 0.05
    plausible_success: float = 0.60
    card_best_action_placements: float = 0.90
    card_sampled_success: float = 0.05
    label_agreement: float = 0.95


UNDECIDED = "undecided at this n"


def interval_verdict(ci, target: float) -> str:
    """How a rate with 95 % interval ``ci`` stands against a ``target`` it should reach: ``reached``
    when the whole interval lies at or above it, ``not reached`` when the whole interval lies below,
    else :data:`UNDECIDED` (the target inside the interval: more trials would tell)."""
    lo, hi = ci
    return "reached" if lo >= target else "not reached" if hi < target else UNDECIDED


NOT_MEASURED = "not measured"


def rate_judgement(k: int, n: int, target: float) -> tuple[list | None, str]:
    """``(95 % Wilson interval, verdict)`` of ``k`` successes in ``n`` trials against ``target``
    (:func:`interval_verdict`); ``(None, "not measured")`` without trials."""
    if not n:
        return None, NOT_MEASURED
    ci = [round(v, 6) for v in wilson_interval(int(k), int(n))]
    return ci, interval_verdict(ci, target)


def phrase(verdict_: str, ci) -> str:
    """A verdict with its interval in words: e.g. ``undecided at this n, interval 87.3-95.9 %``."""
    return verdict_ + (f", interval {100 * ci[0]:.1f}-{100 * ci[1]:.1f} %" if ci else "")


def judged(rows: list[dict], measure: str) -> str:
    """The verdict of the :func:`acceptance_table` row ``measure`` with its 95 % interval where it
    has one (:func:`phrase`; the hand notebook's conclusion)."""
    r = next((r for r in rows if r["measure"] == measure), None)
    if r is None:
        raise KeyError(f"no acceptance row {measure!r}")
    return phrase(r["verdict"], r.get("ci95"))


def judged_rate(fraction: float, n: int, target: float) -> str:
    """:func:`phrase` of a measured fraction of ``n`` trials against ``target`` (its count is
    ``round(fraction * n)``; the conclusion's rates that are not acceptance rows)."""
    ci, v = rate_judgement(round(fraction * n) if n else 0, n, target)
    return phrase(v, ci)


def rare_judgement(k: int, n: int, limit: float) -> tuple[list | None, str]:
    """``(95 % Wilson interval, verdict)`` of a rate that should stay at most ``limit`` (``k`` events
    in ``n`` trials, e.g. unstable episodes): its complement judged against ``1 - limit`` by
    :func:`rate_judgement`, the interval given for the rate itself."""
    ci, v = rate_judgement(int(n) - int(k), n, 1.0 - limit)
    return (None if ci is None else [round(1.0 - ci[1], 6), round(1.0 - ci[0], 6)]), v


def summarize(geometry: pd.DataFrame, plausible: pd.DataFrame, agreement: pd.DataFrame,
              cards: pd.DataFrame) -> dict:
    """The ``metrics/hand.json`` block."""
    g0 = geometry[np.isclose(geometry.q, 0.0)].set_index("gesture")
    per_card = cards.groupby("card").success.any()
    succ = cards[cards.success]
    return {
        "thumb_tip_below_fingertips_m": {g: round(float(v), 4) for g, v in g0.thumb_tip_below_fingertips_m.items()},
        "aperture_m": {g: round(float(v), 4) for g, v in g0.aperture_m.items()},
        "thumb_behind_center_m": {g: round(float(v), 4) for g, v in g0.thumb_behind_center_m.items()},
        "thumb_opposed_at_q0": {g: bool(v) for g, v in g0.opposed.items()},
        "grasp_center_m": [round(float(v), 4) for v in hand.grasp_center_local()],
        "mid_closure_center_m": [round(float(v), 4) for v in mid_closure_center(geometry)],
        "plausible_success_fraction": float(plausible.success.mean()),
        "plausible_success_by_set": {k: float(v) for k, v in plausible.groupby("set").success.mean().items()},
        "plausible_n": int(len(plausible)),
        "plausible_by_gesture": {k: float(v) for k, v in plausible.groupby("gesture").success.mean().items()},
        "plausible_n_by_gesture": {k: int(v) for k, v in plausible.groupby("gesture").size().items()},
        # the hand's net vertical force on the object after closing, in object weights (median;
        # negative presses it onto the table: the previous hand pressed at a median 28 weights)
        "closing_force_z_over_weight_median": float(np.nanmedian(plausible.closing_force_z_over_weight)),
        "closing_presses_down_fraction": float((plausible.closing_force_z_over_weight < -1.0).mean()),
        # the previous hand's thumb landed on the object during the approach (35 of 35 failures)
        "thumb_touches_first_in_approach_fraction": float(
            ((plausible.first_touch_phase == sch.APPROACH) & plausible.first_touch_body.str.startswith("thumb")).mean()),
        "label_agreement_slow": float((agreement.fast_success == agreement.slow_success).mean()),
        "label_agreement_n": int(len(agreement)),
        "label_agreement_successes_fast_slow": [int(agreement.fast_success.sum()), int(agreement.slow_success.sum())],
        "card_sampled_success_fraction": float(cards.success.mean()),
        "card_lift_fraction": float(cards.lifted.mean()),
        "card_best_action_placement_fraction": float(per_card.mean()),
        "card_n_placements": int(len(per_card)),
        "card_n_placements_held": int(per_card.sum()),
        "card_n_trials": int(len(cards)), "card_n_successes": int(cards.success.sum()),
        "card_actions_per_placement": int(cards.groupby("card").size().max()) if len(cards) else 0,
        "card_half_timestep_agreement": float(succ.half_dt_success.mean()) if len(succ) else float("nan"),
        "card_half_timestep_n": int(len(succ)),
    }


def acceptance_table(metrics: dict, timestep: pd.DataFrame) -> list[dict]:
    """The hand's measured acceptance: one row per criterion with the value, its n, the target and
    the verdict. A rate of n trials carries its 95 % Wilson interval and is judged by it
    (:func:`interval_verdict`: ``reached``, ``not reached`` or :data:`UNDECIDED`); a class whose
    grasps never succeed at either timestep is ``no successes`` rather than converged; the other
    rows (counts, forces, distances) compare their value with the target."""
    rows = []

    def row(measure, value, n, target, ok=None):
        ok = (value >= target) if ok is None else ok
        rows.append({"measure": measure, "value": value, "n": n, "target": target,
                     "verdict": "reached" if ok else "not reached"})

    def rate_row(measure, k, n, target, extra=None, informative=True):
        """A rate of ``k`` in ``n`` trials, judged by its interval (:func:`rate_judgement`)."""
        ci, v = rate_judgement(k, n, target)
        rows.append({"measure": measure, "value": k / n if n else float("nan"), "n": n, "target": target,
                     "verdict": v if informative or not n else "no successes"} | ({"ci95": ci} if ci else {})
                    | (extra or {}))

    small = timestep[(timestep["class"] == "small") & (timestep.i % 2 == 1)]  # the sampled actions
    rate_row("small objects (<= 3 cm): sampled-action success", int(small.dt_success.sum()), int(len(small)), 0.05)
    rate_row("cards: sampled-action success", metrics["card_n_successes"], metrics["card_n_trials"], 0.05)
    rate_row("cards: placements with a successful sampled action", metrics["card_n_placements_held"],
             metrics["card_n_placements"], 0.90)
    for cls, v in metrics["timestep_agreement_by_class"].items():
        rate_row(f"labels equal at half the timestep: {cls}", v["n"] - v["changed_half_dt"], v["n"], 0.95,
                 {"shifted_agreement": v["shifted_agreement"]} if "shifted_agreement" in v else None,
                 informative=sum(v["successes_dt_half_dt"]) > 0)
    k_u, n_u = metrics["unstable_simulation_n"]
    ci_u, v_u = rare_judgement(k_u, n_u, 0.002)
    rows.append({"measure": "unstable_simulation among the stage's episodes (at most)",
                 "value": k_u / n_u if n_u else float("nan"), "n": n_u, "target": 0.002, "verdict": v_u}
                | ({"ci95": ci_u} if ci_u else {}))
    n_held = metrics.get("prism_held_n", 0)
    row("prism, sampled actions: held grasps touching the resting face", metrics["prism_resting_face_touch_fraction_held"],
        n_held, 0.5,
        ok=bool(n_held >= 20 and metrics["prism_resting_face_touch_fraction_held"] >= 0.5))
    for g, v in metrics["plausible_by_gesture"].items():
        n = metrics["plausible_n_by_gesture"][g]
        rate_row(f"plausible actions succeed: {g}", round(v * n), n, 0.6)
    reach = metrics.get("test50_reach")
    if reach and reach["n_objects"]:
        # every object held by some sampled action, or its exception proved by the span bound
        proved = all(why == "span" for why in reach["never_held"].values())
        row(f"test50: some of {reach['actions_per_object']} sampled actions lifts and holds it",
            reach["lifted_held_objects"] / reach["n_objects"], reach["n_objects"], 1.0, ok=proved)
    pf = metrics.get("pinch_force")
    if pf and pf["held_after_lift_n"]:
        row("precision pinch of small objects: normal force per side, held after the lift (median) [N]",
            pf["normal_force_per_side_median_n"], pf["held_after_lift_n"], pf["normal_force_needed_n"])
    pinch = metrics.get("pinch")
    if pinch:
        # a two-sided pinch of a small object (<= 3 cm) needs the pads to face each other at such a gap
        gap = min(pinch["facing_tip_gap_m"]) if pinch["facing_tip_gap_m"] else float("inf")
        row("precision: smallest tip gap with the pads facing each other [m]", gap, len(PINCH_QS), 0.03,
            ok=gap <= 0.03)
    return rows


# --------------------------------------------------------------------------- arm and prism

def guarded_descent_trace(target_below_table: float = 0.03, guard: bool = True) -> pd.DataFrame:
    """The open hand (power pre-shape) driven straight down onto the bare table, its palm
    centre aimed ``target_below_table`` m below the table top, as an episode's approach would
    if the action asked for it. Per step: time, palm height, the wrist's servo force, its speed
    and whether the guard has stopped the descent (after which it presses with the guard force
    only)."""
    from dyngrasp.sim import arm as arm_mod

    sc = build_scene(None)
    m = sc.model
    d = sc.new_data()
    quat = np.array([1.0, 0, 0, 0])
    start = np.array([0.0, 0.0, 0.15])
    goal = np.array([0.0, 0.0, -target_below_table])
    set_wrist_pose(m, d, start, quat, teleport=True)
    episode.preshape(m, d, "power")
    mujoco.mj_forward(m, d)
    arm = arm_mod.Arm(m)
    cfg = sc.config.arm
    T = arm_mod.segment_duration(float(np.linalg.norm(goal - start)), cfg)
    q0, q1 = arm_mod.joint_values(start, quat), arm_mod.joint_values(goal, quat)
    n = int(round((T + 0.3) / m.opt.timestep))
    stopped, rows = False, []
    for k in range(n):
        t = k * m.opt.timestep
        f = arm.wrist_force(d)
        if guard and not stopped and k > 0 and np.linalg.norm(f) > cfg.guard_force:
            stopped = True
            q_stop = arm.q(d)
        if stopped:
            arm.press(d, q_stop, cfg.guard_force)
        else:
            p, dp = arm_mod.min_jerk(t / T)
            arm.command(d, q0 + p * (q1 - q0), dp / T * (q1 - q0))
        mujoco.mj_step(m, d)
        v = d.qvel[arm.vadr[:3]]
        rows.append({"t_s": t, "palm_z_m": float(d.body("hand").xpos[2]), "force_z_n": float(f[2]),
                     "force_n": float(np.linalg.norm(f)), "speed_m_s": float(np.linalg.norm(v)),
                     "stopped": stopped})
    return pd.DataFrame(rows)


def arm_summary(guarded: pd.DataFrame, unguarded: pd.DataFrame, arm_cfg, press_s: float = 0.1) -> dict:
    """What the two :func:`guarded_descent_trace` runs show of the arm: its peak Cartesian speed
    against the limit, when the guard stopped the descent, the mean wrist force over the last
    ``press_s`` of the guarded press, and the peak force without the guard [SI units]."""
    dt = float(guarded.t_s.iloc[1] - guarded.t_s.iloc[0])
    last = max(1, int(round(press_s / dt)))
    stops = guarded.loc[guarded.stopped, "t_s"]
    return {"max_speed_m_s": float(guarded.speed_m_s.max()), "speed_limit_m_s": arm_cfg.max_speed,
            "guard_stop_t_s": float(stops.min()) if len(stops) else math.nan,
            "guarded_final_force_n": float(guarded.force_n.iloc[-last:].mean()),
            "unguarded_max_force_n": float(unguarded.force_n.max()), "force_limit_n": arm_cfg.force_limit}


def _prism(cfg: GenConfig, k: int, seed: int):
    """Placement and action ``k`` of :func:`prism_sampled`."""
    from dyngrasp.studies.probes import heatmap_prism

    rng = stream(seed, k)
    obj, yaw = heatmap_prism(float(rng.uniform(-np.pi, np.pi)))
    p = place(obj, rng.uniform(-cfg.workspace_half, cfg.workspace_half, 2), yaw, cfg)
    return obj, p, cfg.action_space.sample(rng, p.phi0)


def prism_frames(cfg: GenConfig, k: int, seed: int, **frame_kw) -> dict:
    """Re-run prism grasp ``k`` of :func:`prism_sampled` exactly, one frame per phase."""
    from dyngrasp.sim.episode.recorders import record_frames

    _, p, u = _prism(cfg, k, seed)
    frame_kw.setdefault("phases", (sch.APPROACH, sch.CLOSE_FINGERS, sch.CLOSE_THUMB, sch.HOLD_LIFTED))
    _, frames = record_frames(p, u, stream(seed, k, PUSH), cfg.episode, **frame_kw)
    return frames


def _prism_item(args):
    from dyngrasp.sim.episode.recorders import LastOnly, Q1AfterLift
    from dyngrasp.sim.quality import object_radius

    cfg, k, seed = args
    obj, p, u = _prism(cfg, k, seed)
    rec = Q1AfterLift(object_radius(obj))
    r = episode.run_episode(p.scene, p.state, p.centroid, p.gesture, u, stream(seed, k, PUSH),
                            cfg.episode, recorder=LastOnly(rec))
    return {"trial": k, "gesture": p.gesture, "success": r.success, "failure": r.failure,
            "resting_face_contacts": rec.resting_face_fraction() if r.lifted else 0.0,
            "n_contacts_after_lift": len(rec.contacts[0]) if r.lifted else 0,
            **dict(zip(actions.ACTION_NAMES, u))}


def prism_sampled(cfg: GenConfig, n: int, seed: int, n_workers: int = 0, progress: bool = True) -> pd.DataFrame:
    """Sampled actions on random placements of the Figure 9 prism (5 x 10 cm, lying on a face),
    with the share of each held grasp's contacts on the face it rested on."""
    return pd.DataFrame(pmap(_prism_item, [(cfg, k, seed) for k in range(n)], n_workers,
                             desc="prism", progress=progress))


# --------------------------------------------------------------------------- gesture gallery
# The paper's Figure 2: each gesture shown on a box, a sphere and a cylinder grasped in it.

GALLERY_SHAPES = ("box", "sphere", "cylinder")
GALLERY_DENSITY = 500.0
"""kg/m^3 (inside the training range): mass = density x mesh volume, as for training shapes."""
GALLERY_OBJECTS = {
    # sizes in m, make_shape's parameters; every object rests on its largest face (lying down)
    "medium_wrap": {"box": {"x": 0.025, "y": 0.025, "z": 0.12},
                    "sphere": {"radius": 0.025},  # a sphere is never rod-shaped: the rule says power
                    "cylinder": {"radius": 0.015, "length": 0.12}},
    "power": {"box": {"x": 0.06, "y": 0.06, "z": 0.05},
              "sphere": {"radius": 0.035},
              "cylinder": {"radius": 0.03, "length": 0.08}},
    "precision": {"box": {"x": 0.03, "y": 0.03, "z": 0.03},
                  "sphere": {"radius": 0.015},
                  "cylinder": {"radius": 0.012, "length": 0.035}},
}
"""Per gesture, a box, a sphere and a cylinder suited to it (the gallery's objects)."""
GALLERY_PAIRS = tuple((g, s) for g in gestures.GESTURES for s in GALLERY_SHAPES)
"""(gesture, shape) in gallery order; a pair's index seeds its tries."""
GALLERY_XY = (0.0, 0.0)
GALLERY_PHI0 = 0.0
"""The placement: footprint centre at the table centre, long axis along world x (phi0 = 0)."""
GALLERY_CAMERA = {"size": (240, 320), "distance": 0.28, "azimuth": 150.0, "elevation": -10.0}
"""The gallery's free camera, looking at the object's centre of mass + 2 cm from ``distance`` m;
``azimuth`` (deg) is relative to the hand's yaw ``phi`` (every panel sees the hand from the same
side, whatever phi0 perception gave a round footprint); size (h, w) px."""
GALLERY_PHASES = (sch.HOLD, sch.HOLD_LIFTED)
"""Rendered phases (every 10th step): ``hold_lifted``, or the closed hand on the table before
the lift when the object was not lifted (the earlier phases only when the episode stopped before)."""


def gallery_object(gesture: str, shape: str) -> objects.ObjectModel:
    """The gallery object of ``(gesture, shape)``, resting on its largest face (deterministic)."""
    params = GALLERY_OBJECTS[gesture][shape]
    e3 = objects.shape_extents(shape, params)[2]
    best = None
    for k in range(32):  # draw resting poses until it lies on its largest face
        obj = objects.make_shape(shape, params, np.random.default_rng([k]), density=GALLERY_DENSITY,
                                 name=f"{gesture}_{shape}")
        if best is None or obj.height < best.height - 1e-9:
            best = obj
        if obj.height <= 1.02 * e3:
            break
    best.params = {**dict(params), "density": GALLERY_DENSITY}
    return best


def _gallery_place(cfg: GenConfig, gesture: str, shape: str):
    obj = gallery_object(gesture, shape)
    return obj, place(obj, GALLERY_XY, GALLERY_PHI0 - obj.long_axis_yaw, cfg)


def _gallery_item(args):
    cfg, k, seed, tries = args
    gesture, shape = GALLERY_PAIRS[k]
    obj, p = _gallery_place(cfg, gesture, shape)
    row = {"pair": k, "gesture": gesture, "shape": shape,
           "sizes": dict(GALLERY_OBJECTS[gesture][shape]),
           "extents_m": [round(float(e), 5) for e in sorted(obj.extents, reverse=True)],
           "mass_kg": float(obj.mass), "rule_gesture": p.gesture, "phi0": float(p.phi0),
           "px_per_m": render_px_per_m(p.scene.model, GALLERY_CAMERA["distance"],
                                       GALLERY_CAMERA["size"][0])}
    for t in range(tries):
        rng = stream(seed, k, t)
        u = plausible_action(rng, p.phi0)
        r = episode.run_episode(p.scene, p.state, p.centroid, gesture, u, rng, cfg.episode,
                                episode.Randomization())
        row.update({"tries_used": t + 1, "success": bool(r.success), "Q": float(r.Q),
                    "lifted": bool(r.lifted), "failure": r.failure,
                    **{n: float(v) for n, v in zip(actions.ACTION_NAMES, u)},
                    "dphi": float(u[5] - p.phi0)})
        if r.success:
            break
    return row


def gesture_gallery(cfg: GenConfig, seed: int, tries: int = 12, n_workers: int = 0, progress: bool = True,
                    pairs=None) -> pd.DataFrame:
    """Every (gesture, shape) of :data:`GALLERY_OBJECTS` grasped in its gesture (not the rule's).

    Each pair's object lies at :data:`GALLERY_XY` with phi0 = :data:`GALLERY_PHI0`; up to
    ``tries`` plausible actions are tried, try ``t`` of pair ``k`` drawn (action, then pushes)
    from ``default_rng([seed, k, t])`` with nominal randomisation, stopping at the first
    success. ``pairs``: optional subset of :data:`GALLERY_PAIRS` (the seeds do not change).
    One row per pair: the gesture, shape, sizes, the rule's gesture for the object, the tries
    used, the last try's outcome and action (``phi`` absolute, ``dphi = phi - phi0``) and the
    scale ``px_per_m`` of :func:`gallery_frames`' image at the object.
    """
    if tries < 1:
        raise ValueError(f"tries must be >= 1, got {tries}")
    ks = range(len(GALLERY_PAIRS)) if pairs is None else [GALLERY_PAIRS.index(tuple(p)) for p in pairs]
    rows = pmap(_gallery_item, [(cfg, k, seed, int(tries)) for k in ks], n_workers,
                desc="gesture gallery", progress=progress)
    return pd.DataFrame(rows)


def gallery_frames(cfg: GenConfig, seed: int, row, camera: dict | None = None):
    """Re-run the chosen try of a :func:`gesture_gallery` row exactly (same object, placement,
    action and pushes) and render it. Returns (episode result, image): the ``hold_lifted``
    frame, or the last phase reached when the grasp failed earlier."""
    from dyngrasp.sim.episode.recorders import record_frames

    cam = {**GALLERY_CAMERA, **(camera or {})}
    k, t = int(row["pair"]), int(row["tries_used"]) - 1
    gesture, shape = GALLERY_PAIRS[k]
    _, p = _gallery_place(cfg, gesture, shape)
    rng = stream(seed, k, t)
    u = plausible_action(rng, p.phi0)
    p = dataclasses.replace(p, gesture=gesture)  # the given gesture, not the rule's
    kw = dict(size=tuple(cam["size"]), distance=cam["distance"], elevation=cam["elevation"],
              azimuth=float(cam["azimuth"] + np.degrees(u[5])))
    r, frames = record_frames(p, u, rng, cfg.episode, episode.Randomization(), phases=GALLERY_PHASES, **kw)
    if not frames:  # stopped before the hold: replay, rendering the closing phases instead
        rng = stream(seed, k, t)
        plausible_action(rng, p.phi0)  # the same draws: the action, then the pushes
        r, frames = record_frames(p, u, rng, cfg.episode, episode.Randomization(),
                                  phases=(sch.APPROACH, sch.CLOSE_FINGERS, sch.CLOSE_THUMB), **kw)
    if not frames:
        raise RuntimeError(f"gallery pair {gesture}/{shape}: no frame recorded ({r.failure})")
    reached = list(frames)  # in the order the phases ran
    return r, frames[reached[-1]]


GALLERY_META = ("gesture", "shape", "success", "Q", "q", "failure", "lifted", "tries_used", "sizes", "extents_m",
                "mass_kg", "rule_gesture", "px_per_m")


def save_gallery(df: pd.DataFrame, frames, out_dir):
    """Save the gallery as panels ``<gesture>_<shape>.png`` plus their index (via
    :func:`dyngrasp.sim.render.save_panels`). ``frames``: the images in ``df``'s row order, or a
    dict by panel name or by row index."""
    from dyngrasp.infra.metrics import clean
    from dyngrasp.sim.render import save_panels

    panels = {}
    for i, (idx, row) in enumerate(df.iterrows()):
        name = f"{row['gesture']}_{row['shape']}"
        if isinstance(frames, dict):
            img = frames[name] if name in frames else frames[idx]
        else:
            img = frames[i]
        panels[name] = (np.asarray(img), {c: clean(row[c]) for c in GALLERY_META if c in row.index})
    return save_panels(out_dir, panels)
