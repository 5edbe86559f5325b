"""Planning time: our planner (1000 candidates, one batched DGQNN pass) against the static
GraspIt!-style baseline, measured in the same run on the same placements.

    python benchmarks/planner.py [--plans 30] [--objects 6] [--static-plans 1] [--out timings/planner_benchmark.json]

Prints the median time per plan with its breakdown (image processing, gesture selection,
action selection), the target (10 ms on this CPU; the paper's time is in dyngrasp/report/published.yaml), the static planner's
median, and the ratio static / ours. The checkpoints of ``dvc repro`` are used when present
(models/), else untrained networks of the same size (the time does not depend on the weights).
With ``--out`` the figures are also written as JSON (the ``planner_benchmark`` stage of
``dvc repro`` writes ``timings/planner_benchmark.json``): ``median_s``, ``p95_s``, ``breakdown``
(median seconds per step), ``static_median_s``, ``static_over_ours``, the CEM planner's
``cem_median_s`` and what was measured.
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import torch  # noqa: E402

from dyngrasp.plan import baselines, planner
from dyngrasp.datasets import dataset
from dyngrasp.sim import objects, perception
from dyngrasp.studies import probes
from dyngrasp.learn.nets import DGQNN, GSNN
from dyngrasp.infra.timings import write_timings
from dyngrasp.report import published
from dyngrasp.infra.paths import REPO_ROOT

TARGET_S = 0.010
PAPER_S = float(published.value("planning_time_s"))


def load_planner(**kw) -> tuple[planner.Planner, str]:
    g, d = REPO_ROOT / "models" / "gsnn.pt", REPO_ROOT / "models" / "dgqnn.pt"
    if g.is_file() and d.is_file():
        return planner.Planner.from_checkpoints(g, d, **kw), "trained checkpoints"
    torch.manual_seed(0)
    return planner.Planner(GSNN(), DGQNN(), **kw), "untrained networks (no models/ yet)"


def scenes(n: int):
    cfg = dataset.GenConfig(kind="grasp", n_objects=1, settle_s=0.3)
    out = []
    for i in range(n):
        rng = np.random.default_rng([99, i])
        obj = objects.random_training_object(rng, kind=objects.TRAINING_TYPES[i % len(objects.TRAINING_TYPES)])
        p = dataset.place(obj, rng.uniform(-0.04, 0.04, 2), float(rng.uniform(-np.pi, np.pi)), cfg)
        d = mujoco.MjData(p.scene.model)
        mujoco.mj_setState(p.scene.model, d, p.state, mujoco.mjtState.mjSTATE_PHYSICS)
        mujoco.mj_forward(p.scene.model, d)
        with perception.DepthCamera(p.scene) as cam:
            out.append((p, obj, cam.render(d)))
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--plans", type=int, default=30, help="plans per object for our planner")
    ap.add_argument("--objects", type=int, default=6)
    ap.add_argument("--static-plans", type=int, default=1, help="static plans per object")
    ap.add_argument("--out", type=Path, default=None, help="also write the figures to this JSON file")
    args = ap.parse_args(argv)
    for k in ("plans", "objects", "static_plans"):
        if getattr(args, k) < 1:
            ap.error(f"--{k.replace('_', '-')} must be a positive integer")
    pl, what = load_planner()
    cem = planner.Planner(pl.gsnn, pl.dgqnn, config=planner.PlannerConfig(cem_iterations=3))
    print(f"planner with {what}; {pl.config.n_candidates} candidates; torch threads {pl.config.threads}")
    sc = scenes(args.objects)
    rows = {"ours": [], "ours_cem": []}
    for k, (p, obj, depth) in enumerate(sc):
        for name, P in (("ours", pl), ("ours_cem", cem)):
            P.plan(depth, np.random.default_rng(0))  # warm-up
            for i in range(args.plans):
                rows[name].append(P.plan(depth, np.random.default_rng([k, i])).timings)
    static_t = []
    for k, (p, obj, depth) in enumerate(sc):
        sp = baselines.StaticGraspPlanner(p.scene, p.state, obj)
        for i in range(args.static_plans):
            t0 = time.perf_counter()
            sp.plan(np.random.default_rng([k, i]))
            static_t.append(time.perf_counter() - t0)
    for name, r in rows.items():
        med = {k: float(np.median([t[k] for t in r])) for k in r[0]}
        print(f"{name:9s} median per plan over {len(r)} plans: total {1000 * med['total']:.2f} ms "
              f"(image processing {1000 * med['image_processing']:.2f}, gesture selection "
              f"{1000 * med['gesture_selection']:.2f}, action selection {1000 * med['action_selection']:.2f}); "
              f"p95 {1000 * float(np.quantile([t['total'] for t in r], 0.95)):.2f} ms")
    ours = float(np.median([t["total"] for t in rows["ours"]]))
    st = float(np.median(static_t))
    print(f"target {1000 * TARGET_S:.0f} ms: {'met' if ours < TARGET_S else 'NOT met'} "
          f"(ours / target = {ours / TARGET_S:.2f}); paper {PAPER_S:g} s: ours is {PAPER_S / ours:.0f}x faster")
    print(f"static baseline median per plan over {len(static_t)} plans: {st:.3f} s; static / ours = {st / ours:.0f}x")
    if args.out is not None:
        r = rows["ours"]
        write_timings(args.out, {
            "median_s": ours, "p95_s": float(np.quantile([t["total"] for t in r], 0.95)),
            "breakdown": {k: float(np.median([t[k] for t in r])) for k in ("image_processing", "gesture_selection",
                                                                          "action_selection")},
            "cem_median_s": float(np.median([t["total"] for t in rows["ours_cem"]])),
            "static_median_s": st, "static_over_ours": st / ours, "target_s": TARGET_S, "paper_s": PAPER_S,
            "target_met": bool(ours <= TARGET_S), "n_plans": len(r), "n_static_plans": len(static_t),
            "n_candidates": pl.config.n_candidates, "networks": what, "torch_threads": pl.config.threads,
            "dgqnn": type(pl.dgqnn).__name__,
            "dgqnn_members": len(pl.dgqnn.members) if hasattr(pl.dgqnn, "members") else 1})
        print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
