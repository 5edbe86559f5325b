"""Grasp-dataset shards on this machine's process pool and on a Dask LocalCluster, same run.

    python benchmarks/scaling.py [--shards N] [--objects-per-shard N]

The same shards (the default grasp dataset's shard size, ``data.objects_per_shard`` objects of
``data.grasps_per_object`` grasps) are generated four times: the local pool (``dyngrasp.executors``,
kind ``local``) with 1 and 2 workers, and a Dask ``LocalCluster`` (kind ``dask``) with 1 and 2
workers. It prints episodes/s for each, checks that every run wrote byte-identical shard files,
and the overhead of Dask per shard: (Dask wall time - local wall time) / local wall time / shards
at the same number of workers (the target: under 5 % of a shard at the default shard size).
Ends with one line: ``local_episodes_per_s=<v> dask_episodes_per_s=<v> dask_overhead=<v>`` (2 workers).
"""
from __future__ import annotations

import argparse
import os
import tempfile
import time
from dataclasses import replace
from functools import partial
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

from dyngrasp import config, dataset  # noqa: E402
from dyngrasp.executors import ExecutorConfig, dask_client, run_shards  # noqa: E402


def _shard(cfg, out, s):
    return dataset.generate_shard(cfg, Path(out), s)


def _run(cfg, shards, ex: ExecutorConfig, root: Path, name: str, client=None) -> tuple[float, dict]:
    out = root / name
    out.mkdir(parents=True)
    t = time.perf_counter()
    run_shards(partial(_shard, cfg, str(out)), range(shards), ex, desc=name, progress=False, client=client)
    wall = time.perf_counter() - t
    return wall, {p.name: dataset.file_sha256(p) for p in sorted(out.glob("shard-*.parquet"))}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--shards", type=int, default=4)
    ap.add_argument("--objects-per-shard", type=int, default=None, help="default: params data.objects_per_shard")
    args = ap.parse_args(argv)
    params = config.load_params()
    ops = args.objects_per_shard or int(params["data"]["objects_per_shard"])
    cfg = replace(config.gen_config(params, "grasp", n_objects=args.shards * ops), objects_per_shard=ops)
    episodes = cfg.n_objects * cfg.grasps_per_object
    print(f"{args.shards} shards of {ops} objects x {cfg.grasps_per_object} grasps ({episodes} episodes per run)")
    rates, walls, digests = {}, {}, {}
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        for w in (1, 2):
            walls[("local", w)], digests[("local", w)] = _run(cfg, args.shards, ExecutorConfig("local", w), root,
                                                              f"local-{w}")
            ex = ExecutorConfig("dask", w)
            client = dask_client(ex)  # started outside the timing, as a cluster would be
            try:
                walls[("dask", w)], digests[("dask", w)] = _run(cfg, args.shards, ex, root, f"dask-{w}", client)
            finally:
                cluster = client.cluster
                client.close()
                cluster.close()
    same = len({tuple(sorted(d.items())) for d in digests.values()}) == 1
    for (kind, w), wall in sorted(walls.items()):
        rates[(kind, w)] = episodes / wall
        print(f"{kind:5s} {w} worker(s): {wall:7.1f} s, {rates[(kind, w)]:6.2f} episodes/s")
    overhead = {w: (walls[("dask", w)] - walls[("local", w)]) / walls[("local", w)] for w in (1, 2)}
    for w, o in overhead.items():
        print(f"Dask overhead at {w} worker(s): {100 * o:+.1f} % of the local wall time "
              f"({(walls[('dask', w)] - walls[('local', w)]) / args.shards:+.2f} s per shard)")
    print(f"shard files byte-identical across the four runs: {same}")
    if not same:
        raise SystemExit("the executors wrote different shard files")
    print(f"local_episodes_per_s={rates[('local', 2)]:.3f} dask_episodes_per_s={rates[('dask', 2)]:.3f} "
          f"dask_overhead={overhead[2]:.4f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
