"""How the DGQNN design in params.yaml (train.dgqnn) was chosen: on development data only.

    python benchmarks/dgqnn_dev_selection.py [--epochs 20] [--dev-trials 2] [--out table.csv]

Trains each candidate design on the training split of the uniform grasp dataset
(``data/grasps``, made by ``dvc repro generate_data``) and reports, per design:

* ROC AUC and average precision on the **validation split** (held-out training objects), and
* the **first-choice success** on the YCB development objects (the 28 outside test50, never
  trained on, never reported as a result): every design ranks the same candidates of the same
  placements and its best one is executed (:func:`dyngrasp.evaluate.evaluation.ablation_study`).

The test split and the unseen, YCB test50 and thin sets are not touched. The GSNN of
``models/gsnn.pt`` gives the gestures (run ``dvc repro train_gsnn`` first).

With ``--planners`` it instead compares the committed planner (``models/``) with the same
networks without the CEM refinement and with the DGQNN from before the on-policy round, on the
same placements of the development sets (the YCB objects outside test50 and the thin
development set; whole episodes, GSNN gestures): the evaluate stage's
``evaluation.planner_selection`` with ``--dev-trials`` placements per object; ``--cem-sweep 1,5``
adds ours with 1 and 5 CEM rounds, paired with the configured ones on the same placements.
"""
from __future__ import annotations

import argparse
import copy
import os
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import pandas as pd  # noqa: E402
from dyngrasp import config
from dyngrasp.datasets import dataset
from dyngrasp.evaluate import evaluation
from dyngrasp.evaluate.evaluation import EvalConfig
from dyngrasp.infra.metrics import paired_change
from dyngrasp.infra.paths import REPO_ROOT
from dyngrasp.learn import checkpoints
from dyngrasp.learn import inputs as learn_inputs
from dyngrasp.learn import schedule
from dyngrasp.learn import scores
from dyngrasp.learn import training
from dyngrasp.learn.schedule import TrainConfig
from dyngrasp.sim import testsets



def designs(base: schedule.TrainConfig) -> dict[str, schedule.TrainConfig]:
    one = replace(base, members=1, class_weight="none")
    return {
        "paper input": replace(one, view_cell_m=0.0),
        "canonical 2 mm": replace(one, view_cell_m=0.002),
        "canonical 4 mm": replace(one, view_cell_m=0.004),
        "canonical 6 mm": replace(one, view_cell_m=0.006),
        "4 mm + balanced": replace(one, view_cell_m=0.004, class_weight="balanced"),
        "6 mm + balanced": replace(one, view_cell_m=0.006, class_weight="balanced"),
        "4 mm + balanced, 3 members, kappa 0": replace(one, view_cell_m=0.004, class_weight="balanced", members=3,
                                                       kappa=0.0),
        "4 mm + balanced, 3 members, kappa 0.5": replace(one, view_cell_m=0.004, class_weight="balanced", members=3,
                                                         kappa=0.5),
        "4 mm + balanced, 3 members, kappa 1": replace(one, view_cell_m=0.004, class_weight="balanced", members=3,
                                                       kappa=1.0),
    }


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--epochs", type=int, default=None, help="override the schedule's epochs")
    ap.add_argument("--dev-trials", type=int, default=2, help="placements per YCB development object")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--only", default="", help="comma-separated design names (default: all)")
    ap.add_argument("--out", type=Path, default=None, help="write the table as CSV")
    ap.add_argument("--planners", action="store_true", help="ours against ours_argmax and ours_round0 on the development sets")
    ap.add_argument("--cem-sweep", default="", metavar="N,N,...",
                    help="with --planners: also ours with each of these CEM round counts, paired with the configured ours")
    args = ap.parse_args(argv)
    params = config.load_params()
    if args.planners:  # what the evaluate stage runs (evaluation.planner_selection), with --dev-trials placements
        ecfg = EvalConfig.from_params(params)
        df, sel = evaluation.planner_selection(ecfg, args.dev_trials, n_workers=args.workers)
        for which, by in sel["sets"].items():
            for method in evaluation.SELECTION_METHODS:
                r = by[method]
                lo, hi = r["ci95"]
                print(f"{which}: {method}: {r['successes']}/{r['n_trials']} = {r['success_rate']:.3f} "
                      f"[{lo:.3f}, {hi:.3f}]")
        for name, c in sel["comparisons"].items():
            per = ", ".join(f"{w} +{b['gained']}/-{b['lost']}" for w, b in c["by_set"].items())
            print(f"{name}: ours against {c['without']} on the same {sel['n_placements']} placements: "
                  f"{c['gained']} gained, {c['lost']} lost ({per}), paired sign test p = {c['p_paired']:.3g}; "
                  f"supported: {c['supported']}, rejected: {c['rejected']}")
        key = ("test_set", "object", "placement")
        ours = df[df["method"] == "ours"].rename(columns={"trial": "placement"})
        for n in [int(x) for x in args.cem_sweep.split(",") if x.strip()]:
            if n < 0:
                ap.error("--cem-sweep takes non-negative round counts")
            dev = {w: evaluation.set_sources(w) for w in testsets.DEVELOPMENT_SETS}
            alt, _ = evaluation.evaluate(dev, replace(ecfg, methods=("ours",), cem_iterations=n, trials=args.dev_trials),
                                         n_workers=args.workers)
            alt = alt.rename(columns={"trial": "placement"})
            pc = paired_change(ours, alt, key=key, outcome="success")
            rates = ", ".join(f"{w} {int(d['success'].sum())}/{len(d)}" for w, d in alt.groupby("test_set", sort=False))
            print(f"ours with {n} CEM rounds: {rates}; against the configured {sel['cem_iterations']} rounds on the same "
                  f"placements: {pc['gained']} gained, {pc['lost']} lost, paired sign test p = {pc['p_paired']:.3g}; "
                  f"median plan {1000 * alt['plan_time_s'].median():.1f} ms")
        if args.out:
            df.to_csv(args.out, index=False)
        return
    base = TrainConfig.from_params(params, "dgqnn")
    if args.epochs:
        base = replace(base, epochs=args.epochs)
    df = dataset.load(REPO_ROOT / "data" / "grasps",
                      columns=["object_id", "depth", "canonical", "gesture", "success", *learn_inputs.GRASP_ACTION_COLUMNS])
    splits = training.split_by_object(df["object_id"], params["train"]["split"], params["train"]["split_seed"])
    cache = {}
    todo = designs(base)
    if args.only:
        todo = {k: v for k, v in todo.items() if k in args.only.split(",")}
    tmp = Path(tempfile.mkdtemp(prefix="dgqnn-dev-"))
    rows, paths, trained = {}, {}, {}
    for name, cfg in todo.items():
        if cfg.view_cell_m not in cache:
            cache[cfg.view_cell_m] = learn_inputs.grasp_arrays(df, cfg.view_cell_m)
        a = cache[cfg.view_cell_m]
        inputs = {k: tuple(x[v] for x in a[:3]) for k, v in splits.items()}
        targets = {k: a[3][v] for k, v in splits.items()}
        t0 = time.perf_counter()
        same = repr(replace(cfg, kappa=1.0))  # designs that differ only in kappa share the trained members
        if same in trained:
            model = copy.deepcopy(trained[same])
            if hasattr(model, "kappa"):
                model.kappa.fill_(cfg.kappa)
        else:
            model, _ = training.train_dgqnn(inputs, targets, cfg, progress=False)
            trained[same] = model
        p = model.predict(*inputs["val"])
        rows[name] = {"val_roc_auc": scores.roc_auc(p, targets["val"]),
                      "val_average_precision": scores.average_precision(p, targets["val"]),
                      "train_s": time.perf_counter() - t0}
        paths[name] = str(checkpoints.save_checkpoint(tmp / f"{len(paths)}.pt", model, cfg))
        print(name, {k: round(v, 4) for k, v in rows[name].items()}, flush=True)
    ecfg = EvalConfig.from_params(params)
    dev = {"ycb_dev": evaluation.set_sources(testsets.DEVELOPMENT_SET)}
    ab = evaluation.ablation_study(dev, ecfg, paths, trials=args.dev_trials, n_workers=args.workers)
    table = pd.DataFrame(rows).T
    table["dev_first_choice_success"] = ab.groupby("variant")["success"].mean().reindex(table.index)
    table["dev_placements"] = ab.groupby("variant").size().reindex(table.index)
    pd.set_option("display.width", 200)
    print(table.round(4))
    if args.out:
        table.to_csv(args.out)


if __name__ == "__main__":
    main()
