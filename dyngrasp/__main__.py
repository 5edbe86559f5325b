"""Command line: ``python -m dyngrasp evaluate --objects DIR --trials N --out results.json``.

Evaluates the trained planner (and, on request, the baselines) on every object in DIR: mesh
files (OBJ/STL; ``--scale`` multiplies the coordinates, e.g. 0.001 for millimetres; the mass
comes from ``--density`` unless ``--mass`` is given) and folders laid out like the YCB ones
(``mesh.stl`` plus ``hull_*.stl``). A broken mesh is reported and skipped. The simulation,
scene and action-space settings come from ``params.yaml`` (``--params``).
"""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from .paths import REPO_ROOT


def _evaluate(args) -> int:
    os.environ.setdefault("MUJOCO_GL", "egl")
    from dataclasses import replace

    from . import config, evaluation

    params = config.load_params(args.params)
    cfg = config.eval_config(params)
    ckpt = Path(args.checkpoints) if args.checkpoints else REPO_ROOT / "models"
    methods = tuple(m.strip() for m in args.methods.split(",") if m.strip()) if args.methods else ("ours",)
    for name, v in (("--scale", args.scale), ("--density", args.density), ("--mass", args.mass)):
        if v is not None and not v > 0:
            print(f"error: {name} must be positive, got {v}", file=sys.stderr)
            return 2
    for name in ("gsnn.pt", Path(cfg.dgqnn_checkpoint).name):
        if not (ckpt / name).is_file():
            print(f"error: checkpoint {ckpt / name} not found (run `dvc repro` or pass --checkpoints DIR)",
                  file=sys.stderr)
            return 2
    try:
        cfg = replace(cfg, trials=args.trials, methods=methods, seed=args.seed,
                      gsnn_checkpoint=str(ckpt / "gsnn.pt"),
                      dgqnn_checkpoint=str(ckpt / Path(cfg.dgqnn_checkpoint).name))
        sources = evaluation.folder_sources(args.objects, scale=args.scale, density=args.density, mass=args.mass)
    except (ValueError, FileNotFoundError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if not sources:
        print(f"error: no mesh files (OBJ/STL) or object folders (mesh.stl) in {args.objects}", file=sys.stderr)
        return 2
    df, skipped = evaluation.evaluate({"files": sources}, cfg, n_workers=args.workers, progress=not args.quiet)
    for s in skipped:
        print(f"skipped {s['object']}: {s['error']}", file=sys.stderr)
    summary = evaluation.summarize(df, skipped) if len(df) else {"methods": {}, "skipped_objects": skipped}
    head = {}
    for method, m in summary["methods"].items():
        head[method] = {"success_rate": m["overall"]["success_rate"], "n_trials": m["overall"]["n_trials"],
                        "ci95": m["overall"]["ci95"], "planning_time_s": m["planning_time_s"]}
    extra = {"success_rate": head.get(methods[0], {}).get("success_rate"), "by_method": head,
             "objects_dir": str(args.objects), "config": evaluation.config_dict(cfg)}
    evaluation.save_results(args.out, df, summary, extra)
    print(f"{'object':32s} {'method':10s} {'success':>9s}  failures")
    for method, m in summary["methods"].items():
        for o in m["per_object"]:
            fails = ", ".join(f"{k} x{v}" for k, v in o["failures"].items()) or "-"
            print(f"{o['object'][:32]:32s} {method:10s} {o['successes']:>3d}/{o['trials']:<5d}  {fails}")
    for method, h in head.items():
        lo, hi = h["ci95"]
        print(f"{method}: success {h['success_rate']:.3f} over {h['n_trials']} trials "
              f"(95% CI {lo:.3f}-{hi:.3f}), median planning time {h['planning_time_s']['median'] * 1000:.1f} ms")
    print(f"wrote {args.out}")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m dyngrasp", description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="command", required=True)
    ev = sub.add_parser("evaluate", help="evaluate the planner on every object in a folder")
    ev.add_argument("--objects", required=True, help="folder of OBJ/STL files and/or YCB-like object folders")
    ev.add_argument("--trials", type=int, default=5, help="random placements per object (default 5)")
    ev.add_argument("--out", required=True, help="results JSON file")
    ev.add_argument("--scale", type=float, default=1.0, help="mesh coordinate factor (0.001 for mm)")
    ev.add_argument("--density", type=float, default=500.0, help="kg/m^3, when --mass is not given")
    ev.add_argument("--mass", type=float, default=None, help="object mass in kg (all objects)")
    ev.add_argument("--checkpoints", default=None, help="folder with gsnn.pt and dgqnn.pt (default: models/)")
    ev.add_argument("--methods", default="ours",
                    help="comma-separated: ours, ours_cem, random, centroid, static (default: ours)")
    ev.add_argument("--params", default=str(REPO_ROOT / "params.yaml"), help="params.yaml to read settings from")
    ev.add_argument("--seed", type=int, default=11)
    ev.add_argument("--workers", type=int, default=0, help="processes (0: this one)")
    ev.add_argument("--quiet", action="store_true", help="no progress bar")
    args = ap.parse_args(argv)
    if args.command == "evaluate":
        return _evaluate(args)
    return 2  # pragma: no cover


if __name__ == "__main__":
    sys.exit(main())
