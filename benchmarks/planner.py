"""Planning time: our planner (1000 candidates per gesture tried, one batched DGQNN pass each,
``--cem-iterations`` CEM rounds, the gesture chosen as ``--gesture-choice`` says; also without the
rounds) against the static
GraspIt!-style baseline, measured in the same run on the same placements.

    python benchmarks/planner.py [--plans 30] [--objects 6] [--dev-objects 6] [--static-plans 1]
                                 [--out timings/planner_benchmark.json]

Two workloads: ``--objects`` training shapes (one of each type in turn) and ``--dev-objects``
YCB development objects (the 28 outside test50, in their resting pose: test-like images, larger
footprints). Prints, per workload, the median and 95th percentile time per plan with the
median breakdown (image processing, gesture selection, action selection), the targets (median
10 ms and p95 15 ms on this CPU; the paper's time is in dyngrasp/report/published.yaml), the
static planner's median and the ratio static / ours. The checkpoints of ``dvc repro`` are used
when present (models/), else untrained networks of the same size (the time does not depend on
the weights). With ``--out`` the figures are also written as JSON (the ``planner_benchmark``
stage of ``dvc repro`` writes ``timings/planner_benchmark.json``): ``median_s``, ``p95_s``,
``breakdown`` (training shapes), ``dev`` (the same for the YCB development objects),
``static_median_s``, ``static_over_ours``, ``argmax`` (the same without the CEM refinement), ``target_met``
(both targets on both workloads) and what was measured.
"""
from __future__ import annotations

import argparse
from dataclasses import replace
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
# as in an evaluation worker (dyngrasp.infra.parallel): one BLAS / OpenMP thread, set before numpy loads
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import torch  # noqa: E402

from dyngrasp.plan import baselines, planner
from dyngrasp.datasets import dataset
from dyngrasp.sim import objects, perception, testsets
from dyngrasp.studies import probes
from dyngrasp.learn.nets import DGQNN, GSNN
from dyngrasp.infra.timings import write_timings
from dyngrasp.report import published
from dyngrasp.infra.paths import REPO_ROOT

TARGET_S = 0.010  # median per plan
TARGET_P95_S = 0.015
PAPER_S = float(published.value("planning_time_s"))


def load_planner(**kw) -> tuple[planner.Planner, str]:
    g, d = REPO_ROOT / "models" / "gsnn.pt", REPO_ROOT / "models" / "dgqnn.pt"
    if g.is_file() and d.is_file():
        return planner.Planner.from_checkpoints(g, d, **kw), "trained checkpoints"
    torch.manual_seed(0)
    return planner.Planner(GSNN(), DGQNN(), **kw), "untrained networks (no models/ yet)"


def _seen(p, obj):
    d = mujoco.MjData(p.scene.model)
    mujoco.mj_setState(p.scene.model, d, p.state, mujoco.mjtState.mjSTATE_PHYSICS)
    mujoco.mj_forward(p.scene.model, d)
    with perception.DepthCamera(p.scene) as cam:
        return p, obj, cam.render(d)


def scenes(n: int):
    """``n`` training shapes (the types in turn), placed near the table centre, settled, seen."""
    cfg = dataset.GenConfig(kind="grasp", n_objects=1, settle_s=0.3)
    out = []
    for i in range(n):
        rng = np.random.default_rng([99, i])
        obj = objects.random_training_object(rng, kind=objects.TRAINING_TYPES[i % len(objects.TRAINING_TYPES)])
        out.append(_seen(dataset.place(obj, rng.uniform(-0.04, 0.04, 2), float(rng.uniform(-np.pi, np.pi)), cfg), obj))
    return out


def dev_scenes(n: int):
    """The first ``n`` YCB development objects (outside test50) in their resting pose, placed like
    the training shapes."""
    names = testsets.test_set_names(testsets.DEVELOPMENT_SET)
    if n > len(names):
        raise ValueError(f"there are {len(names)} YCB development objects, not {n}")
    cfg = dataset.GenConfig(kind="grasp", n_objects=1, settle_s=0.3)
    out = []
    for i in range(n):
        rng = np.random.default_rng([98, i])
        obj = testsets.test_object(testsets.DEVELOPMENT_SET, i)
        out.append(_seen(dataset.place(obj, rng.uniform(-0.04, 0.04, 2), float(rng.uniform(-np.pi, np.pi)), cfg), obj))
    return out


def plan_times(P, sc, plans: int) -> list[dict]:
    """The timings of ``plans`` plans on each scene (after one warm-up plan)."""
    rows = []
    for k, (p, obj, depth) in enumerate(sc):
        P.plan(depth, np.random.default_rng(0))  # warm-up
        for i in range(plans):
            rows.append(P.plan(depth, np.random.default_rng([k, i])).timings)
    return rows


def summary(r: list[dict]) -> dict:
    tot = [t["total"] for t in r]
    return {"median_s": float(np.median(tot)), "p95_s": float(np.quantile(tot, 0.95)), "n_plans": len(r),
            "breakdown": {k: float(np.median([t[k] for t in r])) for k in ("image_processing", "gesture_selection",
                                                                          "action_selection")}}


def met(s: dict) -> bool:
    return s["median_s"] <= TARGET_S and s["p95_s"] <= TARGET_P95_S


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--plans", type=int, default=30, help="plans per object for our planner")
    ap.add_argument("--objects", type=int, default=6, help="training shapes")
    ap.add_argument("--dev-objects", type=int, default=6, help="YCB development objects (0: none)")
    ap.add_argument("--static-plans", type=int, default=1, help="static plans per object")
    ap.add_argument("--cem-iterations", type=int, default=3,
                    help="CEM refinement rounds of our planner (params evaluate.cem_iterations; 0: the plain argmax)")
    ap.add_argument("--gesture-choice", choices=planner.GESTURE_CHOICES, default="outcome",
                    help="how our planner picks the gesture (params evaluate.gesture_choice; gsnn: the GSNN's argmax)")
    ap.add_argument("--out", type=Path, default=None, help="also write the figures to this JSON file")
    args = ap.parse_args(argv)
    for k in ("plans", "objects", "static_plans"):
        if getattr(args, k) < 1:
            ap.error(f"--{k.replace('_', '-')} must be a positive integer")
    if args.cem_iterations < 0:
        ap.error("--cem-iterations must be a non-negative integer")
    if not 0 <= args.dev_objects <= len(testsets.test_set_names(testsets.DEVELOPMENT_SET)):
        ap.error(f"--dev-objects must be between 0 and {len(testsets.test_set_names(testsets.DEVELOPMENT_SET))}")
    loaded, what = load_planner()
    # ours without the refinement (ours_argmax: sample-filter-argmax for each gesture tried), and ours
    argmax = planner.Planner(loaded.gsnn, loaded.dgqnn,
                             config=replace(loaded.config, gesture_choice=args.gesture_choice))
    pl = planner.Planner(argmax.gsnn, argmax.dgqnn, config=replace(argmax.config, cem_iterations=args.cem_iterations))
    print(f"planner with {what}; {pl.config.n_candidates} candidates per gesture tried, {args.cem_iterations} CEM "
          f"rounds, gesture choice {args.gesture_choice}; torch threads {pl.config.threads}")
    sc = scenes(args.objects)
    dev = dev_scenes(args.dev_objects)
    workloads = {"training shapes": sc, **({"YCB development": dev} if dev else {})}
    # every plan time by (planner, workload), each workload timed with both planners in turn
    res = {(who, work): summary(plan_times(p, scenes_, args.plans))
           for work, scenes_ in workloads.items() for who, p in (("ours", pl), ("argmax", argmax))}
    static_t = []
    for k, (p, obj, depth) in enumerate(sc):
        sp = baselines.StaticGraspPlanner(p.scene, p.state, obj)
        for i in range(args.static_plans):
            t0 = time.perf_counter()
            sp.plan(np.random.default_rng([k, i]))
            static_t.append(time.perf_counter() - t0)
    for (who, work), r in sorted(res.items(), key=lambda kv: kv[0][0] != "ours"):
        b = r["breakdown"]
        name = work if who == "ours" else f"argmax, {work}"
        print(f"{name:22s} over {r['n_plans']} plans: median {1000 * r['median_s']:.2f} ms (image processing "
              f"{1000 * b['image_processing']:.2f}, gesture selection {1000 * b['gesture_selection']:.2f}, action "
              f"selection {1000 * b['action_selection']:.2f}); p95 {1000 * r['p95_s']:.2f} ms")
    ours_res = {work: r for (who, work), r in res.items() if who == "ours"}
    ok = all(met(r) for r in ours_res.values())
    ours = ours_res["training shapes"]["median_s"]
    st = float(np.median(static_t))
    print(f"targets median {1000 * TARGET_S:.0f} ms and p95 {1000 * TARGET_P95_S:.0f} ms on every workload: "
          f"{'met' if ok else 'NOT met'} ("
          + ", ".join(f"{k}: median / target {r['median_s'] / TARGET_S:.2f}, p95 / target {r['p95_s'] / TARGET_P95_S:.2f}"
                      for k, r in ours_res.items()) + ")")
    print(f"static baseline median per plan over {len(static_t)} plans: {st:.3f} s; static / ours = {st / ours:.0f}x "
          f"(the paper's {PAPER_S:g} s was measured on other hardware: not comparable)")
    if args.out is not None:
        r, a = res[("ours", "training shapes")], res[("argmax", "training shapes")]
        d = res.get(("ours", "YCB development"))
        write_timings(args.out, {
            "median_s": r["median_s"], "p95_s": r["p95_s"], "breakdown": r["breakdown"],
            "dev": ({**d, "objects": [o.name for _, o, _ in dev]} if d else None),
            "cem_iterations": args.cem_iterations, "gesture_choice": args.gesture_choice,
            "argmax": {"median_s": a["median_s"], "p95_s": a["p95_s"], "breakdown": a["breakdown"],
                       "dev": res.get(("argmax", "YCB development"))},
            "static_median_s": st, "static_over_ours": st / ours, "target_s": TARGET_S, "target_p95_s": TARGET_P95_S,
            "paper_s": PAPER_S, "target_met": bool(ok), "n_plans": r["n_plans"], "n_static_plans": len(static_t),
            "n_candidates": pl.config.n_candidates, "networks": what, "torch_threads": pl.config.threads,
            "dgqnn": type(pl.dgqnn).__name__,
            "dgqnn_members": len(pl.dgqnn.members) if hasattr(pl.dgqnn, "members") else 1})
        print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
