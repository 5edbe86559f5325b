"""World micro-benchmarks: scene build, physics step, depth render, pooling, perception.

    python benchmarks/world.py [--repeats N]

Prints each timing and, as the baseline of the same run, the bare `mj_step` rate of the
hand alone without contacts; ends with one summary line.
"""
from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from dyngrasp.sim import objects, perception, scene


def _time(fn, repeats):
    fn()  # warm up
    t = time.perf_counter()
    for _ in range(repeats):
        fn()
    return (time.perf_counter() - t) / repeats


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=20)
    a = ap.parse_args()
    rng = np.random.default_rng(0)
    obj = objects.random_training_object(rng, kind="prism")
    build_s = _time(lambda: scene.build_scene(obj, pos_xy=(0.01, 0.0), yaw=0.3), a.repeats)
    sc = scene.build_scene(obj, pos_xy=(0.01, 0.0), yaw=0.3)
    d = sc.new_data()
    n = 2000

    def steps(model, data):
        for _ in range(n):
            mujoco.mj_step(model, data)

    step_s = _time(lambda: steps(sc.model, d), 3) / n
    bare = scene.build_scene(None)
    bd = bare.new_data()
    bare_step_s = _time(lambda: steps(bare.model, bd), 3) / n
    with perception.DepthCamera(sc) as cam:
        render_s = _time(lambda: cam.render(d), a.repeats)
        depth = cam.render(d)
    pool_s = _time(lambda: perception.pool_depth(depth), a.repeats)
    est_s = _time(lambda: perception.estimate_pose(depth, sc.config.camera), a.repeats)
    print(f"scene build (MjSpec compile):  {1000 * build_s:8.2f} ms")
    print(f"mj_step, hand + prism + table: {1e6 * step_s:8.2f} us  ({1 / step_s:,.0f} steps/s)")
    print(f"mj_step, hand alone (baseline): {1e6 * bare_step_s:7.2f} us  ({1 / bare_step_s:,.0f} steps/s)")
    print(f"depth image 320x240 (ray cast): {1000 * render_s:7.2f} ms")
    print(f"min-pool to 32x24:             {1000 * pool_s:8.3f} ms")
    print(f"centroid + phi0 estimate:      {1000 * est_s:8.2f} ms")
    print(f"steps_per_s={1 / step_s:.0f} bare_steps_per_s={1 / bare_step_s:.0f} "
          f"step_ratio_vs_bare={bare_step_s / step_s:.3f} render_ms={1000 * render_s:.2f} "
          f"perception_ms={1000 * (render_s + pool_s + est_s):.2f}")


if __name__ == "__main__":
    main()
