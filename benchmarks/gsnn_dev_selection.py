"""How the GSNN schedule in params.yaml (train.gsnn) was chosen: on the validation split only.

    python benchmarks/gsnn_dev_selection.py [--only NAME,...]

Trains the GSNN on the training split of the gesture dataset (``data/gestures``, made by
``dvc repro generate_data``) with the canonical input of ``train.gsnn.view_cell_m`` and each
candidate schedule, and prints the final and best validation accuracy. The test split is not
touched. Training is seeded and deterministic, so the table is the same on every run.
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from dataclasses import replace
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import pandas as pd  # noqa: E402
from dyngrasp import config
from dyngrasp.datasets import dataset
from dyngrasp.infra.paths import REPO_ROOT
from dyngrasp.learn import checkpoints
from dyngrasp.learn import inputs
from dyngrasp.learn import schedule
from dyngrasp.learn import training
from dyngrasp.learn.schedule import TrainConfig



def designs(base: schedule.TrainConfig) -> dict[str, schedule.TrainConfig]:
    t2 = replace(base, momentum=0.5, epochs=30, flip_augment=False)  # Table 2's schedule
    return {
        "Table 2 (momentum 0.5, 30 epochs)": t2,
        "momentum 0.9": replace(t2, momentum=0.9),
        "momentum 0.9, 60 epochs": replace(t2, momentum=0.9, epochs=60),
        "momentum 0.9, 4 mm view": replace(t2, momentum=0.9, view_cell_m=0.004),
        "lr 0.05": replace(t2, lr=0.05),
        "momentum 0.9 + flips": replace(t2, momentum=0.9, flip_augment=True),
        "momentum 0.9 + flips, 60 epochs": replace(t2, momentum=0.9, epochs=60, flip_augment=True),
        "momentum 0.9 + flips, 100 epochs": replace(t2, momentum=0.9, epochs=100, flip_augment=True),
    }


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", default="", help="comma-separated design names (default: all)")
    args = ap.parse_args(argv)
    params = config.load_params()
    base = TrainConfig.from_params(params, "gsnn")
    df = dataset.load(REPO_ROOT / "data" / "gestures", columns=["object_id", "gesture", "depth", "canonical"])
    splits = training.split_by_object(df["object_id"], params["train"]["split"], params["train"]["split_seed"])
    todo = designs(base)
    if args.only:
        todo = {k: v for k, v in todo.items() if k in args.only.split(",")}
    cache, rows = {}, {}
    for name, cfg in todo.items():
        if cfg.view_cell_m not in cache:
            cache[cfg.view_cell_m] = inputs.gesture_arrays(df, cfg.view_cell_m)
        x, y = cache[cfg.view_cell_m]
        model = checkpoints.new_model("GSNN", cfg)
        model.set_normalisation(x[splits["train"]])
        t0 = time.perf_counter()
        h = training.train(model, {k: (x[v],) for k, v in splits.items()}, {k: y[v] for k, v in splits.items()},
                           cfg, progress=False)
        rows[name] = {"val_accuracy": float(h["val_accuracy"].iloc[-1]), "best_val_accuracy": float(h["val_accuracy"].max()),
                      "train_loss": float(h["train_loss"].iloc[-1]), "val_loss": float(h["val_loss"].iloc[-1]),
                      "train_s": time.perf_counter() - t0}
        print(name, {k: round(v, 4) for k, v in rows[name].items()}, flush=True)
    pd.set_option("display.width", 200)
    print(pd.DataFrame(rows).T.round(4))


if __name__ == "__main__":
    main()
