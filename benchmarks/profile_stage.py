"""Where a stage's inner loop spends its time: a profile, per item and per worker, old code beside new.

    python benchmarks/profile_stage.py --stage gesture|grasp|plan|plan-dev [--n N] [--top 15]
                                       [--workers 2] [--cem-iterations K] [--threads T]
                                       [--against PATH] [--json FILE]

Workloads (the pipeline's own code, parameters from the checkout's ``params.yaml``):

* ``gesture``: gesture-set images (``dataset.object_rows_uniform`` of the gesture set): draw an
  object, build and settle its scene, render the depth image, estimate the pose, make the maps;
* ``grasp``: grasp-set objects, each with its ``grasps_per_object`` dynamic episodes;
* ``plan`` / ``plan-dev``: ``Planner.plan`` with the trained checkpoints on the planner
  benchmark's training shapes / YCB development objects (``benchmarks/planner.py``), with
  ``--cem-iterations`` CEM rounds (default: params ``evaluate.cem_iterations``, the evaluated
  ``ours``; 0: the argmax planner) and ``--threads`` torch threads per process (default 1, as in
  an evaluation worker).

It reports, for the same items: the time per item in this process without the profiler; with
``--workers W`` (default 2) the time per item per worker when W worker processes run it together
(what a stage's pool gets: on a 2-core machine the workers share the cores with nothing else);
then the profile (cProfile) of one process, grouped (MuJoCo stepping, ray casting, compiling,
torch, scipy, trimesh, numpy, other Python) and as its top functions by own time.

``--against PATH`` runs the same items with the library of another checkout (e.g. a worktree of
the previous commit: ``git worktree add /tmp/old HEAD~1``) in a subprocess of this invocation, and
prints its numbers beside these with the ratio old / new: a before/after measured side by side.
"""
from __future__ import annotations

import argparse
import cProfile
import io
import json
import os
import pstats
import subprocess
import sys
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))  # planner.py, the planning benchmark's scenes

STAGES = ("gesture", "grasp", "plan", "plan-dev")
DEFAULT_N = {"gesture": 60, "grasp": 4, "plan": 6, "plan-dev": 6}
PLANS_PER_SCENE = 10
# dyngrasp.infra.parallel.WORKER_THREAD_VARS, spelled out: --against runs this script with an older
# library, which may not define it
THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")
GROUPS = (  # (label, substrings of pstats' function labels), first match wins
    ("MuJoCo: mj_step", ("mj_step",)),
    ("MuJoCo: ray casting", ("mj_multiRay", "mj_ray")),
    ("MuJoCo: compile / parse", ("_specs.compile", "from_file", "from_string", "MjData")),
    ("MuJoCo: other", ("mujoco",)),
    ("torch", ("torch",)),
    ("scipy", ("scipy", "qhull")),
    ("trimesh", ("trimesh",)),
    ("numpy", ("numpy", "method 'reduce'", "ufunc")),
)


# --------------------------------------------------------------------------- the workloads

def _params():
    from dyngrasp.config import load_params

    return load_params()


def _gen(kind):
    from dyngrasp.datasets.dataset import GenConfig

    return GenConfig.from_params(_params(), kind, n_objects=100_000)


def prepare(stage: str, lo: int, hi: int, cem: int = 0, threads: int = 1):
    """The work of items ``lo`` to ``hi`` of ``stage``, as ``(run, count)``: ``run()`` computes them
    (what is timed and profiled); what a stage does once, not per item (the planner's networks,
    the planning scenes), is done here."""
    if stage in ("gesture", "grasp"):
        from dyngrasp.datasets import dataset

        cfg = _gen(stage)

        def run():
            for i in range(lo, hi):
                dataset.object_rows_uniform(cfg, i)
        return run, hi - lo
    import numpy as np

    saved = {k: os.environ.get(k) for k in THREAD_VARS}
    import planner as bench  # it sets one BLAS thread for its own runs: not for the code measured here

    for k, v in saved.items():
        if v is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = v
    from dataclasses import replace

    from dyngrasp.plan import planner

    loaded, _ = bench.load_planner()
    pl = planner.Planner(loaded.gsnn, loaded.dgqnn, config=replace(loaded.config, cem_iterations=int(cem),
                                                                   threads=int(threads)))
    sc = (bench.scenes if stage == "plan" else bench.dev_scenes)(hi)[lo:hi]

    def run():
        for k, (_, _, depth) in enumerate(sc):
            for i in range(PLANS_PER_SCENE):
                pl.plan(depth, np.random.default_rng([lo + k, i]))
    return run, (hi - lo) * PLANS_PER_SCENE


def _warm(stage: str, cem: int = 0, threads: int = 1) -> None:
    """Imports, caches and the first item's set-up, outside the timed and profiled part."""
    prepare(stage, 0, 1, cem, threads)[0]()


def _worker(args):
    stage, lo, hi, cem, threads = args
    _warm(stage, cem, threads)
    run, n = prepare(stage, lo, hi, cem, threads)
    t = time.perf_counter()
    run()
    return n, time.perf_counter() - t


def _group(label: str) -> str:
    for name, keys in GROUPS:
        if any(k in label for k in keys):
            return name
    return "other Python"


def measure(stage: str, n: int, workers: int, top: int, cem: int = 0, threads: int = 1) -> dict:
    """The per-item times and the profile of ``n`` items of ``stage`` (see the module doc)."""
    import dyngrasp
    from dyngrasp.infra.parallel import pmap

    _warm(stage, cem, threads)
    run, items = prepare(stage, 1, 1 + n, cem, threads)
    t = time.perf_counter()
    run()
    per_item = (time.perf_counter() - t) / items
    per_worker = None
    if workers > 1:  # every worker computes the same items, at the same time
        res = pmap(_worker, [(stage, 1, 1 + n, cem, threads)] * workers, n_workers=workers, progress=False)
        per_worker = max(r[1] / r[0] for r in res)  # the slower worker's time per item
    prof = cProfile.Profile()
    prof.enable()
    run()
    prof.disable()
    st = pstats.Stats(prof, stream=io.StringIO())
    total = sum(v[2] for v in st.stats.values())  # own times add up to the run
    groups: dict[str, float] = {}
    funcs = []
    for (file, line, name), (cc, nc, tt, ct, callers) in st.stats.items():
        label = f"{name}" if file == "~" else f"{Path(file).name}:{line}({name})"
        full = f"{file}:{name}"
        groups[_group(full)] = groups.get(_group(full), 0.0) + tt
        funcs.append((tt, nc, label))
    funcs.sort(reverse=True)
    return {"stage": stage, "library": str(Path(dyngrasp.__file__).resolve().parent), "items": items,
            "cem_iterations": int(cem) if stage.startswith("plan") else None,
            "threads": int(threads) if stage.startswith("plan") else None,
            "per_item_s": per_item, "per_item_per_worker_s": per_worker, "workers": workers,
            "profile_total_s": total,
            "groups": {k: v / items for k, v in sorted(groups.items(), key=lambda kv: -kv[1])},
            "top": [{"function": lab, "calls_per_item": nc / items, "own_s_per_item": tt / items}
                    for tt, nc, lab in funcs[:top]]}


# --------------------------------------------------------------------------- reporting

def _ms(v):
    return "-" if v is None else f"{1000 * v:.2f}"


def report(new: dict, old: dict | None = None) -> str:
    unit = "plan" if new["stage"].startswith("plan") else "item"
    what = (f"; {new['cem_iterations']} CEM rounds, {new['threads']} torch thread(s) per process"
            if new.get("cem_iterations") is not None else "")
    out = [f"stage {new['stage']}: {new['items']} {unit}s{what}; library {new['library']}"]
    cols = ["", "this code"] + (["--against", "old / new"] if old else [])
    rows = [(f"ms per {unit}, one process", new["per_item_s"], old and old["per_item_s"]),
            (f"ms per {unit} per worker, {new['workers']} workers", new["per_item_per_worker_s"],
             old and old["per_item_per_worker_s"])]
    out.append(" | ".join(cols))
    for label, a, b in rows:
        line = [label, _ms(a)]
        if old:
            line += [_ms(b), f"{b / a:.2f}" if a and b else "-"]
        out.append(" | ".join(line))
    out.append(f"\nprofile, own time per {unit} [ms] by group (profiler overhead included):")
    names = list(new["groups"]) + [g for g in (old or {}).get("groups", {}) if g not in new["groups"]]
    for g in names:
        a, b = new["groups"].get(g), (old or {}).get("groups", {}).get(g)
        out.append(f"  {g:28s} {_ms(a):>8s}" + (f"  {_ms(b):>8s}" if old else ""))
    out.append(f"\ntop functions by own time (this code), ms per {unit} and calls per {unit}:")
    for f in new["top"]:
        out.append(f"  {1000 * f['own_s_per_item']:8.3f}  {f['calls_per_item']:9.1f}  {f['function']}")
    if old:
        out.append(f"\ntop functions by own time (--against), ms per {unit} and calls per {unit}:")
        for f in old["top"]:
            out.append(f"  {1000 * f['own_s_per_item']:8.3f}  {f['calls_per_item']:9.1f}  {f['function']}")
    return "\n".join(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--stage", choices=STAGES, required=True)
    ap.add_argument("--n", type=int, default=None, help="items (images, objects, or planning scenes)")
    ap.add_argument("--workers", type=int, default=2, help="worker processes for the per-worker time (1: skip)")
    ap.add_argument("--top", type=int, default=15)
    ap.add_argument("--against", type=Path, default=None, help="another checkout whose library to measure too")
    ap.add_argument("--cem-iterations", type=int, default=None,
                    help="plan stages: CEM rounds (default: params evaluate.cem_iterations; 0: argmax)")
    ap.add_argument("--threads", type=int, default=1, help="plan stages: torch threads per process (default 1)")
    ap.add_argument("--json", type=Path, default=None, help="also write the numbers to this file")
    ap.add_argument("--quiet", action="store_true", help="no report (with --json)")
    args = ap.parse_args(argv)
    n = args.n if args.n is not None else DEFAULT_N[args.stage]
    if n < 1 or args.workers < 1 or args.top < 1 or args.threads < 1:
        ap.error("--n, --workers, --top and --threads must be positive")
    cem = args.cem_iterations if args.cem_iterations is not None else int(_params()["evaluate"]["cem_iterations"])
    if cem < 0:
        ap.error("--cem-iterations must be a non-negative integer")
    if args.stage == "plan-dev":
        from dyngrasp.sim import testsets

        most = len(testsets.test_set_names(testsets.DEVELOPMENT_SET))
        if 1 + n > most:
            ap.error(f"--stage plan-dev uses 1 + n development objects; there are {most}")
    old = None
    if args.against is not None:
        root = args.against.resolve()
        if not (root / "dyngrasp" / "__init__.py").is_file():
            ap.error(f"--against {root}: no dyngrasp library there")
        with_old = subprocess.run(
            [sys.executable, str(Path(__file__).resolve()), "--stage", args.stage, "--n", str(n), "--workers",
             str(args.workers), "--top", str(args.top), "--cem-iterations", str(cem), "--threads", str(args.threads),
             "--json", "/dev/stdout", "--quiet"],
            cwd=root, env=dict(os.environ, PYTHONPATH=str(root)), capture_output=True, text=True)
        if with_old.returncode:
            print(with_old.stderr, file=sys.stderr)
            return with_old.returncode
        old = json.loads(with_old.stdout.strip().splitlines()[-1])
    new = measure(args.stage, n, args.workers, args.top, cem, args.threads)
    if args.json is not None:
        text = json.dumps(new)
        if str(args.json) == "/dev/stdout":
            print(text)
        else:
            args.json.write_text(text + "\n")
    if not args.quiet:
        print(report(new, old))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
