"""MJWarp (the gpu extra) against the CPU episode: the same grasps, their labels compared.

    python benchmarks/gpu_equivalence.py [--objects N] [--grasps G] [--seed S] [--device cpu|cuda:0]
                                         [--throughput-worlds W]

``--objects`` training objects (drawn as the grasp dataset draws them, with seed ``--seed``, not
the dataset's), ``--grasps`` uniform grasp actions each: every episode is simulated by
:func:`dyngrasp.datasets.dataset.object_rows_uniform` (MuJoCo on this CPU) and by
:func:`dyngrasp.datasets.mjwarp.object_rows` (one MJWarp batch of ``--grasps`` worlds per object), with the same
objects, placements, actions, randomisations and push forces. MJWarp is float32 and not
bit-deterministic on a GPU, so agreement is measured, not identity: the fraction of episodes with
the same success label, the Pearson correlation of Q, the agreement of the failure reasons.
Rates: episodes/s of the CPU path (one process) and of MJWarp on its device; on a CUDA device a
batch of ``--throughput-worlds`` worlds of one object gives the GPU's episodes/s and the time for
the paper's 300,000 grasps (``gpu_episodes_per_s`` is null when no GPU is present; the MJWarp
CPU-device rate is reported apart, it is not a GPU figure). The rates go to
``timings/gpu_equivalence.json`` (wall times never go into metrics; ``gpu_episodes_per_s`` is
repeated in the metrics file, where the checks read it).

Each object's paired rows are cached under ``runs/gpu_equivalence/`` (atomically; keyed by the
configuration, the code of both paths and the hand model), so an
interrupted run resumes. Writes ``metrics/gpu_equivalence.json``, the paired episodes
(``metrics/gpu_equivalence_episodes.csv``) and ``figures/gpu_equivalence.png``.
"""
from __future__ import annotations

import argparse
import json
import os
import time
from dataclasses import replace
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from dyngrasp import config
from dyngrasp.datasets import dataset
from dyngrasp.datasets import mjwarp as warp_data
from dyngrasp.datasets.dataset import GenConfig
from dyngrasp.infra.metrics import write_metrics
from dyngrasp.infra.paths import REPO_ROOT
from dyngrasp.infra.timings import write_timings
from dyngrasp.report import published
from dyngrasp.sim.episode import mjwarp


PAPER_GRASPS = int(published.value("n_grasps"))  # the paper's dataset size
ID_KEYS = ("sample", "object_id", "object_type", "gesture", "grasp")  # the same in both rows
LABEL_KEYS = ("success", "Q", "x_cm2", "failure", "lifted", "n_steps", "max_penetration_m")  # compared


def _pair(cfg, i: int, device: str, cache: Path) -> dict:
    f = cache / f"object-{i:05d}.json"
    if f.exists():
        return json.loads(f.read_text())
    t = time.perf_counter()
    cpu = dataset.object_rows_uniform(cfg, i)
    t_cpu = time.perf_counter() - t
    t = time.perf_counter()
    warp = warp_data.object_rows(cfg, i, device=device)
    t_warp = time.perf_counter() - t
    rows = [{**{k: c[k] for k in ID_KEYS + LABEL_KEYS}, **{f"warp_{k}": w[k] for k in LABEL_KEYS},
             "push_forces_equal": bool(np.array_equal(c["push_forces"], w["push_forces"]))}
            for c, w in zip(cpu, warp)]
    out = {"rows": rows, "cpu_s": t_cpu, "warp_s": t_warp, "device": device}
    tmp = f.with_suffix(".tmp")
    tmp.write_text(json.dumps(out, default=float))
    os.replace(tmp, f)
    return out


def _throughput(cfg, worlds: int, device: str) -> float:
    """Episodes/s of one MJWarp batch of ``worlds`` grasps of object 0 (full episodes, no early exit)."""
    from dyngrasp.sim.episode.cpu import Randomization

    ps = dataset.place_sample(cfg, 0)
    state = dataset.physics_state(ps.scene, ps.data)
    rng = np.random.default_rng([cfg.seed, 0, 10**6])
    actions = [cfg.action_space.sample(rng, ps.est.phi0) for _ in range(worlds)]
    rngs = [np.random.default_rng([cfg.seed, 0, 10**6, j]) for j in range(worlds)]
    rnds = [Randomization.draw(r, cfg.randomization) for r in rngs]
    mjwarp.run_batch(ps.scene, state, ps.est.centroid, ps.label, actions[:8], rngs[:8], cfg.episode, rnds[:8],
                  device=device)  # compile and warm up
    t = time.perf_counter()
    mjwarp.run_batch(ps.scene, state, ps.est.centroid, ps.label, actions, rngs, replace(cfg.episode, early_exit=False),
                  rnds, device=device)
    return worlds / (time.perf_counter() - t)


def summarize(df: pd.DataFrame) -> dict:
    """Agreement of the paired labels: success, Q (Pearson), failure reasons."""
    q, wq = df["Q"].to_numpy(float), df["warp_Q"].to_numpy(float)
    return {"n_episodes": int(len(df)),
            "success_agreement": float((df["success"] == df["warp_success"]).mean()),
            "q_correlation": float(np.corrcoef(q, wq)[0, 1]) if len(df) > 1 and q.std() > 0 and wq.std() > 0
            else float("nan"),
            "q_mean_abs_difference": float(np.abs(q - wq).mean()),
            "failure_agreement": float((df["failure"] == df["warp_failure"]).mean()),
            "cpu_success_fraction": float(df["success"].mean()),
            "warp_success_fraction": float(df["warp_success"].mean()),
            "push_forces_identical": bool(df["push_forces_equal"].all())}


def plot(df: pd.DataFrame, s: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from dyngrasp.report.plotting import save_figure

    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4.2))
    a.scatter(df["Q"], df["warp_Q"], s=9, alpha=0.5)
    a.plot([-1, 1], [-1, 1], color="0.5", lw=0.8)
    a.set_xlabel("Q, MuJoCo (CPU, float64)")
    a.set_ylabel("Q, MJWarp (float32)")
    a.set_title(f"{s['n_episodes']} episodes: Pearson r = {s['q_correlation']:.3f}")
    reasons = sorted(set(df["failure"]) | set(df["warp_failure"]), key=lambda r: (r != "", r))
    ct = pd.crosstab(df["failure"].replace("", "success"), df["warp_failure"].replace("", "success"))
    names = [r or "success" for r in reasons]
    ct = ct.reindex(index=names, columns=names, fill_value=0)
    b.imshow(ct.to_numpy(), cmap="Blues")
    for (y, x), v in np.ndenumerate(ct.to_numpy()):
        b.text(x, y, str(v), ha="center", va="center", fontsize=7)
    b.set_xticks(range(len(names)), names, rotation=60, ha="right", fontsize=7)
    b.set_yticks(range(len(names)), names, fontsize=7)
    b.set_xlabel("MJWarp outcome")
    b.set_ylabel("CPU outcome")
    b.set_title(f"success agreement {100 * s['success_agreement']:.1f} %")
    fig.tight_layout()
    save_figure(fig, path)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--objects", type=int, default=10)
    ap.add_argument("--grasps", type=int, default=50, help="grasps per object: the worlds of one batch")
    ap.add_argument("--seed", type=int, default=77)
    ap.add_argument("--device", default=None, help="Warp device (default: cuda:0 if present, else cpu)")
    ap.add_argument("--throughput-worlds", type=int, default=4096, help="batch for the GPU rate (CUDA only)")
    ap.add_argument("--cache", default=str(REPO_ROOT / "runs" / "gpu_equivalence"))
    ap.add_argument("--out", default=str(REPO_ROOT / "metrics" / "gpu_equivalence.json"))
    ap.add_argument("--timings", default=str(REPO_ROOT / "timings" / "gpu_equivalence.json"))
    ap.add_argument("--figure", default=str(REPO_ROOT / "figures" / "gpu_equivalence.png"))
    args = ap.parse_args(argv)
    if args.objects < 1 or args.grasps < 1:
        ap.error("--objects and --grasps must be positive")
    if not mjwarp.available():
        raise SystemExit("the MJWarp backend needs the gpu extra: pip install -e '.[gpu]'")
    device = args.device or mjwarp.default_device()
    params = config.load_params()
    cfg = replace(GenConfig.from_params(params, "grasp", n_objects=args.objects, seed=args.seed),
                  grasps_per_object=args.grasps)
    # keyed by the configuration, the code of both episode paths and the hand model (dataset.code_key)
    key = dataset.code_key(("dyngrasp.datasets.mjwarp", "dyngrasp.sim.episode.mjwarp", __name__))
    cache = Path(args.cache) / f"{cfg.hash()}-{key}-{device.replace(':', '')}"
    cache.mkdir(parents=True, exist_ok=True)
    from dyngrasp.infra.progress import bar

    pairs = [_pair(cfg, i, device, cache) for i in bar(range(args.objects), desc="objects", unit="obj")]
    df = pd.DataFrame([r for p in pairs for r in p["rows"]])
    s = summarize(df)
    cpu_s, warp_s = sum(p["cpu_s"] for p in pairs), sum(p["warp_s"] for p in pairs)
    episodes = len(df)
    on_gpu = device.startswith("cuda")
    gpu_rate = _throughput(cfg, args.throughput_worlds, device) if on_gpu else None
    import mujoco
    import mujoco_warp
    import warp

    metrics = {**s, "objects": args.objects, "grasps_per_object": args.grasps, "seed": args.seed,
               "device": device, "gpu": mjwarp.gpu_name() if on_gpu else None,
               # the contract names this rate here; null unless measured on a GPU (timings/ has all rates)
               "gpu_episodes_per_s": gpu_rate,
               "versions": {"mujoco": mujoco.__version__, "mujoco_warp": getattr(mujoco_warp, "__version__", "4.0.0"),
                            "warp": warp.__version__}}
    rates = {"device": device, "gpu": metrics["gpu"], "cpu_episodes_per_s": episodes / cpu_s,
             "mjwarp_batch_episodes_per_s": episodes / warp_s,  # with early exits, batches of --grasps
             "mjwarp_batch_worlds": args.grasps, "gpu_episodes_per_s": gpu_rate,
             "gpu_throughput_worlds": args.throughput_worlds if on_gpu else None,
             "paper_grasps": PAPER_GRASPS,
             "paper_grasps_s_gpu": PAPER_GRASPS / gpu_rate if gpu_rate else None,
             "paper_grasps_s_cpu_one_process": PAPER_GRASPS / (episodes / cpu_s)}
    write_metrics(args.out, metrics)
    write_timings(args.timings, rates)
    df.round(6).to_csv(Path(args.out).with_name("gpu_equivalence_episodes.csv"), index=False)
    plot(df, s, Path(args.figure))
    print(f"{episodes} episodes on {device}: success agreement {100 * s['success_agreement']:.1f} %, "
          f"Q correlation {s['q_correlation']:.4f}, failure reasons agree {100 * s['failure_agreement']:.1f} %")
    print(f"CPU (MuJoCo, one process): {rates['cpu_episodes_per_s']:.2f} episodes/s; MJWarp on {device}: "
          f"{rates['mjwarp_batch_episodes_per_s']:.2f} episodes/s in batches of {args.grasps}")
    if gpu_rate:
        print(f"GPU: {gpu_rate:.0f} episodes/s in a batch of {args.throughput_worlds}; the paper's {PAPER_GRASPS:,} "
              f"grasps in {rates['paper_grasps_s_gpu'] / 60:.1f} min")
    else:
        print("no GPU was available: gpu_episodes_per_s is null (the MJWarp rate above is Warp's CPU device)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
