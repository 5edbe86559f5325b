"""Parameter profiles: ``smoke`` (minutes), the default (``params.yaml``) and ``paper`` (the paper's scale).

A profile other than the default is a file ``profiles/<name>.yaml`` of overrides, merged key by
key into ``params.yaml`` and validated. ``make repro PROFILE=<name>`` (``python -m dyngrasp.config.profiles
run <name>``) copies the project's tracked files into ``runs/<name>/``, writes the merged
``params.yaml`` there and runs ``dvc repro`` in that copy, so the committed default results in the
checkout are never overwritten; the run's wall time is recorded in ``timings/profiles/<name>.json``
of the checkout. :func:`estimate_paper_s` estimates the paper profile's run time on this machine
from the rates the default run measured (it takes too long to run here), and
:func:`estimate_on_workers_s` on a Dask cluster of N workers.
"""
from __future__ import annotations

import argparse
import copy
import os
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import yaml

from dyngrasp.config import validate
from dyngrasp.infra.checks import ParamsError
from dyngrasp.infra.paths import REPO_ROOT

PROFILES_DIR = "profiles"
RUNS_DIR = "runs"
DEFAULT = "default"


def available(root: str | Path = REPO_ROOT) -> list[str]:
    return [DEFAULT] + sorted(p.stem for p in (Path(root) / PROFILES_DIR).glob("*.yaml"))


def merge(base: dict, overrides: dict, where: str = "") -> dict:
    """``base`` with ``overrides`` merged into it key by key; an override of an unknown key is an error."""
    out = copy.deepcopy(base)
    for k, v in overrides.items():
        key = f"{where}{k}"
        if k not in out:
            raise ParamsError(f"profile overrides {key!r}, which params.yaml does not have")
        if isinstance(v, dict) and isinstance(out[k], dict):
            out[k] = merge(out[k], v, key + ".")
        else:
            out[k] = copy.deepcopy(v)
    return out


def params_for(name: str, root: str | Path = REPO_ROOT) -> dict:
    """The validated parameters of profile ``name``."""
    root = Path(root)
    base = yaml.safe_load((root / "params.yaml").read_text())
    if name == DEFAULT:
        return base
    f = root / PROFILES_DIR / f"{name}.yaml"
    if not f.is_file():
        raise ParamsError(f"unknown profile {name!r} (available: {', '.join(available(root))})")
    overrides = yaml.safe_load(f.read_text()) or {}
    if not isinstance(overrides, dict):
        raise ParamsError(f"{f}: expected a mapping of overrides")
    params = merge(base, overrides)
    validate(params, f"profile {name}")
    return params


def project_files(root: str | Path = REPO_ROOT) -> list[str]:
    """The files git tracks or would track (not ignored) under ``root``."""
    out = subprocess.run(["git", "ls-files", "--cached", "--others", "--exclude-standard", "-z"], cwd=root,
                         check=True, capture_output=True, text=True).stdout
    return [f for f in out.split("\0") if f and (Path(root) / f).is_file()]


def stage_outputs(root: str | Path = REPO_ROOT) -> list[str]:
    """Every path ``dvc.yaml`` declares as a stage output (outs, metrics, plots)."""
    stages = yaml.safe_load((Path(root) / "dvc.yaml").read_text())["stages"]
    out = []
    for st in stages.values():
        for kind in ("outs", "metrics", "plots"):
            for o in st.get(kind, []) or []:
                out.append(next(iter(o)) if isinstance(o, dict) else str(o))
    return out


def prepare(name: str, dest: str | Path, root: str | Path = REPO_ROOT) -> Path:
    """A copy of the project in ``dest`` with profile ``name``'s ``params.yaml``, a git repository
    of its own so that DVC runs there.

    A new copy gets no ``dvc.lock`` (every stage runs). An existing one keeps its own
    ``dvc.lock`` and stage outputs: only the sources are refreshed, so ``dvc repro`` there
    resumes, re-running what the refreshed sources changed.
    """
    root, dest = Path(root), Path(dest)
    params = params_for(name, root)
    resume = (dest / "dvc.lock").is_file()
    outs = [o.rstrip("/") for o in stage_outputs(root)]

    def is_output(f: str) -> bool:
        return f == "dvc.lock" or any(f == o or f.startswith(o + "/") for o in outs)

    for f in project_files(root):
        if f.startswith(RUNS_DIR + "/") or (resume and is_output(f)):
            continue
        d = dest / f
        d.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(root / f, d)
    (dest / "params.yaml").write_text(f"# profile {name}: params.yaml merged with {PROFILES_DIR}/{name}.yaml\n"
                                      + yaml.safe_dump(params, sort_keys=False))
    if not resume:
        (dest / "dvc.lock").unlink(missing_ok=True)
    if not (dest / ".git").exists():
        subprocess.run(["git", "init", "-q"], cwd=dest, check=True)
    return dest


def run(name: str, root: str | Path = REPO_ROOT, dvc: str | None = None) -> int:
    """``dvc repro`` of profile ``name`` in ``runs/<name>/``; records its wall time."""
    root = Path(root)
    if name == DEFAULT:
        dest = root
    else:
        dest = prepare(name, root / RUNS_DIR / name, root)
    dvc = dvc or shutil.which("dvc") or str(Path(sys.executable).with_name("dvc"))
    env = dict(os.environ, PYTHONPATH=str(dest))  # the copy's library
    t0 = time.perf_counter()
    rc = subprocess.run([dvc, "repro"], cwd=dest, env=env).returncode
    wall = time.perf_counter() - t0
    if rc == 0:
        from dyngrasp.infra.timings import write_timings

        write_timings(root / "timings" / "profiles" / f"{name}.json",
                      {"profile": name, "wall_time_s": wall, "results": str((dest / "RESULTS.md").relative_to(root))})
        print(f"profile {name}: dvc repro took {wall / 60:.1f} min; results in {dest / 'RESULTS.md'}")
    return rc


# --------------------------------------------------------------------------- run-time estimate

CLUSTER_WORKERS = 256
"""Workers of the README's SLURM example (8 jobs of 32 single-threaded workers), for
:func:`estimate_on_workers_s`."""


@dataclass(frozen=True)
class Spread:
    """A part of a stage that runs as shards on the workers: ``worker_s`` worker-seconds in
    ``batches`` sequential batches (on-policy rounds) of ``shards`` shards each."""
    worker_s: float
    shards: int
    batches: int = 1

    def wall_s(self, n_workers: int, overhead: float = 0.0) -> float:
        """Wall time [s] on ``n_workers`` workers: whole waves of equal shards, each shard
        ``1 + overhead`` times its own cost (Dask's measured overhead per shard)."""
        per_shard = self.worker_s / (self.batches * self.shards)
        return self.batches * -(-self.shards // n_workers) * per_shard * (1.0 + overhead)


def _paper_estimate(stage_s: dict[str, float], data_t: dict, default: dict, paper: dict,
                    dgqnn_t: dict | None) -> tuple[dict[str, float], dict[str, tuple[list[Spread], float]]]:
    """:func:`estimate_paper_s`'s stage times, and per stage the parts of them spread over the
    workers (with the wall time [s] those parts take in the estimate)."""
    d0, d1 = default["data"], paper["data"]
    workers = max(int(d1.get("n_workers", 1)), 1)
    grasp_row_s = data_t["grasp_worker_s"] / max(data_t["grasp_rows"], 1)
    image_s = data_t["gesture_worker_s"] / max(data_t["gesture_rows"], 1)

    def side(d):
        return int(round(0.06 / d["heatmap_step_m"])) + 1

    def cells(d):
        return side(d) * side(d) * d["heatmap_trials"]

    def onpolicy(p):
        o = p.get("train", {}).get("onpolicy") or {}
        return int(o.get("rounds", 0)), int(o.get("n_objects", 0)), int(o.get("grasps_per_object", 0))

    def onpolicy_rows(p):
        rounds, n_objects, per_object = onpolicy(p)
        return rounds * n_objects * per_object

    grasps0 = d0["n_grasp_objects"] * d0["grasps_per_object"]
    grasps1 = d1["n_grasp_objects"] * d1["grasps_per_object"]
    per_shard = int(d1["objects_per_shard"])
    out = dict(stage_s)
    spread: dict[str, tuple[list[Spread], float]] = {}
    if "generate_data" in out:
        # the run's own duration, less the default heat map and whatever generation ran this time,
        # plus generating the paper's datasets and heat map from scratch
        fixed = max(out["generate_data"] - data_t.get("grasp_generation_this_run_s", 0.0)
                    - data_t.get("gesture_generation_this_run_s", 0.0)
                    - cells(d0) / data_t["episodes_per_s_per_worker"] / workers, 0.0)
        parts = [Spread(grasps1 * grasp_row_s, -(-d1["n_grasp_objects"] // per_shard)),
                 Spread(d1["n_gesture_images"] * image_s, -(-d1["n_gesture_images"] // (10 * per_shard))),
                 Spread(cells(d1) / data_t["episodes_per_s_per_worker"], side(d1) * side(d1))]
        generate = sum(part.worker_s for part in parts) / workers
        out["generate_data"] = fixed + generate
        spread["generate_data"] = (parts, generate)
    if "train_gsnn" in out:
        out["train_gsnn"] *= d1["n_gesture_images"] / d0["n_gesture_images"]
    if "train_dgqnn" in out:
        t = dgqnn_t or {}
        gen0, fit0 = sum(t.get("onpolicy_generation_s", [])), sum(t.get("onpolicy_retrain_s", []))
        uniform0 = max(out["train_dgqnn"] - gen0 - fit0, 0.0)
        r0, r1 = onpolicy_rows(default), onpolicy_rows(paper)
        gen1 = gen0 * r1 / r0 if r0 else 0.0
        out["train_dgqnn"] = (uniform0 * grasps1 / grasps0 + gen1
                              + (fit0 * (grasps1 + r1) / (grasps0 + r0) if r0 else 0.0))
        rounds, n_objects, _ = onpolicy(paper)
        if gen1 and rounds and n_objects:  # each round's shards on the default run's workers
            w0 = max(int(d0.get("n_workers", 1)), 1)
            spread["train_dgqnn"] = ([Spread(gen1 * w0, -(-n_objects // per_shard), rounds)], gen1)
    h0, h1 = default.get("hardware_twin"), paper.get("hardware_twin")
    if "hardware_twin" in out and h0 and h1:
        out["hardware_twin"] *= (len(h1["objects"]) * h1["placements"]) / (len(h0["objects"]) * h0["placements"])
    return out, spread


def estimate_paper_s(stage_s: dict[str, float], data_t: dict, default: dict, paper: dict,
                     dgqnn_t: dict | None = None) -> dict[str, float]:
    """Estimated wall time [s] of every stage at ``paper``'s parameters on this machine, from the
    default run's stage times ``stage_s`` (``timings/stages``, by stage name), its data rates
    ``data_t`` (``timings/data.json``) and the DGQNN stage's split ``dgqnn_t``
    (``timings/dgqnn.json``: on-policy generation and re-training):

    * ``generate_data``: generation scales with the episodes and images (at the measured rates per
      worker), the Figure 4E heat map with its cells x trials;
    * ``train_gsnn``: with the gesture images;
    * ``train_dgqnn``: the uniform-data training with the grasps, each on-policy round's episodes
      with its objects x grasps x rounds, its re-training with all the rows it trains on;
    * ``hardware_twin``: the rehearsal's trials, objects x placements;
    * every other stage (world, hand, planner benchmark, evaluation, Q1, figures) does not depend
      on the profile's parameters: its measured time.
    """
    return _paper_estimate(stage_s, data_t, default, paper, dgqnn_t)[0]


def estimate_on_workers_s(stage_s: dict[str, float], data_t: dict, default: dict, paper: dict,
                          dgqnn_t: dict | None = None, n_workers: int = CLUSTER_WORKERS,
                          overhead: float = 0.0) -> dict[str, float]:
    """:func:`estimate_paper_s` on ``n_workers`` Dask workers: the simulation that runs as shards
    (the grasp and gesture datasets and the heat map of ``generate_data``, each on-policy round's
    episodes of ``train_dgqnn``) spread over the workers in whole waves of shards, each shard
    ``1 + overhead`` times its cost (``overhead``: Dask's measured overhead per shard,
    ``timings/scaling.json``; negative values count as 0); the training (one process) and every
    other stage as estimated on this machine, so the figure is an upper bound for those stages.
    """
    if isinstance(n_workers, bool) or not isinstance(n_workers, int) or n_workers < 1:
        raise ValueError(f"n_workers must be a positive integer, got {n_workers!r}")
    out, spread = _paper_estimate(stage_s, data_t, default, paper, dgqnn_t)
    o = max(float(overhead), 0.0)
    for k, (parts, wall) in spread.items():
        out[k] = max(out[k] - wall, 0.0) + sum(part.wall_s(n_workers, o) for part in parts)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m dyngrasp.config.profiles", description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="dvc repro of a profile (in runs/<name>/ unless it is the default)")
    r.add_argument("name")
    s = sub.add_parser("show", help="print a profile's merged params.yaml")
    s.add_argument("name")
    sub.add_parser("list", help="the available profiles")
    args = ap.parse_args(argv)
    try:
        if args.command == "list":
            print("\n".join(available()))
            return 0
        if args.command == "show":
            print(yaml.safe_dump(params_for(args.name), sort_keys=False))
            return 0
        return run(args.name)
    except ParamsError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())

