"""DGQNN training throughput on this CPU, and the paper-scale wall time it implies.

    python benchmarks/training.py [--samples N] [--epochs E]

Trains the DGQNN with Table 2's batch size on synthetic data of the real shapes (depth
32 x 24, 7 action values, gesture) from memory, with 1 thread (the baseline, measured in the
same run) and with all cores. Ends with one line
``train_samples_per_s=... paper_scale_minutes=... paper_scale_minutes_fast_schedule=...
threads_speedup=...``, where paper_scale_minutes is 240,000 training rows (80 % of 300,000) x
100 epochs (Table 2) at that rate, and the fast schedule's uses its epochs (``train.dgqnn_fast``).
"""
from __future__ import annotations

import argparse
import os
import time

import numpy as np
import torch

from dyngrasp.learn import training
from dyngrasp.learn import checkpoints
from dyngrasp.learn import schedule
from dyngrasp.learn.schedule import TrainConfig


def rate(samples, epochs, threads, batch=100):
    rng = np.random.default_rng(0)
    x = (0.5 + rng.normal(0, 0.01, (samples, 24, 32))).astype(np.float32)
    a = rng.normal(size=(samples, 7)).astype(np.float32)
    g = rng.integers(0, 3, samples)
    y = rng.integers(0, 2, samples)
    cfg = schedule.TrainConfig(lr=1e-4, batch_size=batch, epochs=epochs, momentum=0.9, seed=0, threads=threads)
    m = checkpoints.new_model("DGQNN", cfg)
    m.set_normalisation(x, a)
    t = time.perf_counter()
    hist = training.train(m, {"train": (x, a, g)}, {"train": y}, cfg)
    wall = time.perf_counter() - t
    return samples * epochs / float(hist["train_time_s"].iloc[-1]), wall


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--samples", type=int, default=20000)
    ap.add_argument("--epochs", type=int, default=2)
    a = ap.parse_args()
    r1, _ = rate(a.samples, a.epochs, 1)
    rn, _ = rate(a.samples, a.epochs, os.cpu_count() or 1)
    best = max(r1, rn)
    minutes = 240_000 * 100 / best / 60
    from dyngrasp.config import load_params

    fast_epochs = TrainConfig.from_params(load_params(), "dgqnn_fast").epochs
    fast_minutes = 240_000 * fast_epochs / best / 60
    print(f"1 thread: {r1:,.0f} samples/s; {os.cpu_count()} threads: {rn:,.0f} samples/s (torch {torch.__version__})")
    print(f"paper scale (240k training rows x 100 epochs, Table 2): {minutes:.1f} min at {best:,.0f} samples/s; "
          f"with the fast schedule ({fast_epochs} epochs, params train.dgqnn_fast): {fast_minutes:.1f} min "
          f"(target: under 10 min; compare their test metrics in metrics/dgqnn.json)")
    print(f"train_samples_per_s={best:.0f} paper_scale_minutes={minutes:.2f} "
          f"paper_scale_minutes_fast_schedule={fast_minutes:.2f} threads_speedup={rn / r1:.2f}")


if __name__ == "__main__":
    main()
