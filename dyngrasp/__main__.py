"""Command line: ``python -m dyngrasp evaluate --objects DIR [--trials N] [--out results.json]``.

Evaluates the trained planner (and, on request, the baselines: ``--methods``) on the objects
in DIR, ``--trials`` random placements each (default 5), and writes the per-trial rows and the
summary to ``--out`` (default ``results.json``).

Objects. A folder that is itself an object (``mesh.stl`` plus its ``hull_*.stl`` collision
hulls, like ``assets/ycb/mug``) is one object. Any other folder holds objects: mesh files
(OBJ/STL; ``--scale`` multiplies the coordinates, e.g. 0.001 for millimetres) and sub-folders
laid out like the YCB ones. ``hull_*.stl`` files are never objects. A broken mesh is reported
and skipped.

Mass. ``--mass`` (kg, every object) when given; else the ``mass_kg`` that the folder's
``objects.json`` (name -> {"mass_kg": ..., "test50": ...}, like ``assets/ycb/objects.json``;
for a folder that is itself an object, the one in the folder above it) lists for the object;
else ``--density`` (kg/m^3, default 500) times its volume. The printed table and the results
JSON (``objects``, and ``mass_kg``/``mass_source`` of every trial) say which mass each object
got and where it came from.

Selection. ``--test50``: only the objects whose ``objects.json`` entry has ``test50`` true (an
error without an objects.json); ``--list FILE``: only the names in FILE (one a line, ``#``
starts a comment; an unknown name is an error).

Convex decomposition. A mesh without hull files gets its collision hulls from CoACD, cached
under ``.cache/coacd`` by a hash of the mesh and the settings. The meshes with no cache entry
yet are decomposed first, in parallel on the workers, with a progress bar per mesh.
``--decomposition fast`` uses coarser CoACD settings (several times faster, rougher hulls,
cached apart from the default ones); the preset used is printed and in the results JSON
(``decomposition``).

Workers and checkpoints. ``--workers`` processes (default: the cores this process may use; 0:
this process) run the trials, the progress bar counting trials per second; ``--scheduler
tcp://host:8786`` runs them on that Dask cluster instead (README "Dask"). ``--checkpoints``
(default ``models/``) holds ``gsnn.pt`` and ``dgqnn.pt``. The simulation, scene and
action-space settings come from ``params.yaml`` (``--params``). Bad arguments (a missing
folder, no objects, unknown names, ``--test50`` without objects.json, non-positive numbers, a
missing checkpoint) end with exit status 2 and a message on standard error.
"""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from dyngrasp.infra.paths import REPO_ROOT
from dyngrasp.evaluate.evaluation import EvalConfig


CHECKPOINT_STAGES = {"gsnn.pt": "train_gsnn", "dgqnn.pt": "train_dgqnn", "dgqnn_round0.pt": "train_dgqnn"}


def default_workers() -> int:
    """The number of cores this process may run on (all of the machine's where unknown)."""
    from dyngrasp.infra.provenance import available_cores

    return available_cores()


def _error(message: str) -> int:
    print(f"error: {message}", file=sys.stderr)
    return 2


def missing_checkpoint_message(path: Path) -> str:
    """What to do about a missing network checkpoint."""
    stage = CHECKPOINT_STAGES.get(path.name, "train_gsnn train_dgqnn")
    try:
        shown = path.resolve().relative_to(REPO_ROOT.resolve())
    except ValueError:
        shown = path
    return (f"checkpoint {shown} not found. The trained networks are committed to git under models/ "
            f"(`git checkout -- {shown}` restores it); `dvc repro {stage}` trains it again; or pass "
            "--checkpoints DIR, a folder holding gsnn.pt and dgqnn.pt")


def _evaluate(args) -> int:
    """``evaluate``: the arguments checked, :func:`~dyngrasp.evaluate.evaluation.evaluate_folder` run,
    its table printed."""
    os.environ.setdefault("MUJOCO_GL", "egl")  # before anything imports mujoco; inherited by the workers
    from dyngrasp import config
    from dyngrasp.evaluate import evaluation
    from dyngrasp.infra.executors import ExecutorConfig

    if args.trials < 1:
        return _error(f"--trials must be a positive number of placements per object, got {args.trials}")
    workers = default_workers() if args.workers is None else args.workers
    if workers < 0:
        return _error(f"--workers must be 0 (this process) or a positive number of processes, got {workers}")
    try:
        executor = (ExecutorConfig("dask", address=args.scheduler) if args.scheduler else
                    ExecutorConfig("local", workers))
    except ValueError as exc:
        return _error(f"--scheduler: {exc}")
    for name, v in (("--scale", args.scale), ("--density", args.density), ("--mass", args.mass)):
        if v is not None and not v > 0:
            return _error(f"{name} must be positive, got {v}")
    try:
        cfg = EvalConfig.from_params(config.load_params(args.params))
    except (ValueError, FileNotFoundError) as exc:
        return _error(str(exc))
    methods = tuple(m.strip() for m in args.methods.split(",") if m.strip()) if args.methods else ("ours",)
    try:
        res = evaluation.evaluate_folder(
            args.objects, cfg, Path(args.checkpoints) if args.checkpoints else REPO_ROOT / "models", args.out,
            methods=methods, trials=args.trials, seed=args.seed, scale=args.scale, density=args.density,
            mass=args.mass, test50=args.test50, name_list=args.list, decomposition=args.decomposition,
            workers=workers, executor=executor, progress=not args.quiet)
    except evaluation.FolderEvaluationError as exc:
        return _error(missing_checkpoint_message(exc.checkpoint) if exc.checkpoint else str(exc))
    print(f"{'object':32s} {'mass kg':>8s} {'mass from':16s} {'method':10s} {'success':>9s}  failures")
    for method, m in res["summary"]["methods"].items():
        for o in m["per_object"]:
            fails = ", ".join(f"{k} x{v}" for k, v in o["failures"].items()) or "-"
            print(f"{o['object'][:32]:32s} {o['mass_kg']:8.4f} {o['mass_source']:16s} {method:10s} "
                  f"{o['successes']:>3d}/{o['trials']:<5d}  {fails}")
    for method, h in res["by_method"].items():
        lo, hi = h["ci95"]
        med = h["planning_time_s"].get("median", float("nan"))
        print(f"{method}: success {h['success_rate']:.3f} over {h['n_trials']} trials "
              f"(95% CI {lo:.3f}-{hi:.3f}), median planning time {med * 1000:.1f} ms")
    print(f"wrote {args.out}")
    return 0


def main(argv=None) -> int:
    """The command line: ``python -m dyngrasp evaluate --objects DIR ...`` (see ``--help``).

    Args:
        argv: the arguments (default: ``sys.argv[1:]``).

    Returns:
        The exit status: 0 on success, 2 for bad input (a missing checkpoint, folder or name list, an
        unknown method or scheduler address), with the reason on standard error.
    """
    ap = argparse.ArgumentParser(prog="python -m dyngrasp", description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="command", required=True)
    ev = sub.add_parser("evaluate", help="evaluate the planner on every object in a folder",
                        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ev.add_argument("--objects", required=True,
                    help="an object folder (mesh.stl + hull_*.stl), or a folder of OBJ/STL files and object folders")
    ev.add_argument("--trials", type=int, default=5, help="random placements per object (default 5)")
    ev.add_argument("--out", default="results.json", help="results JSON file (default: results.json)")
    ev.add_argument("--scale", type=float, default=1.0, help="mesh coordinate factor (0.001 for mm)")
    ev.add_argument("--density", type=float, default=500.0,
                    help="kg/m^3, for objects with neither --mass nor a mass in objects.json (default 500)")
    ev.add_argument("--mass", type=float, default=None, help="object mass in kg (all objects; overrides objects.json)")
    ev.add_argument("--test50", action="store_true",
                    help="only the objects whose objects.json entry has test50 true")
    ev.add_argument("--list", default=None, metavar="FILE",
                    help="only the objects named in FILE (one a line, # comments)")
    ev.add_argument("--decomposition", default="default", choices=("default", "fast"),
                    help="CoACD preset for meshes without hull files (default: default; fast: coarser, quicker)")
    ev.add_argument("--checkpoints", default=None, help="folder with gsnn.pt and dgqnn.pt (default: models/)")
    ev.add_argument("--methods", default="ours",
                    help="comma-separated: paper, ours, ours_argmax, ours_round0, ours_gsnn_gesture, random, centroid, static "
                         "(default: ours)")
    ev.add_argument("--params", default=str(REPO_ROOT / "params.yaml"), help="params.yaml to read settings from")
    ev.add_argument("--seed", type=int, default=11)
    ev.add_argument("--workers", type=int, default=None,
                    help=f"processes (default: the cores this process may use, {default_workers()} here; "
                         "0: this one)")
    ev.add_argument("--scheduler", default="", metavar="ADDRESS",
                    help="run the trials on the Dask scheduler at ADDRESS (tcp://host:8786) instead of --workers")
    ev.add_argument("--quiet", action="store_true", help="no progress bars")
    args = ap.parse_args(argv)
    if args.command == "evaluate":
        return _evaluate(args)
    return 2  # pragma: no cover


if __name__ == "__main__":
    sys.exit(main())
