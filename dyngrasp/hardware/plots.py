"""The hardware notebook's figures: the camera's and the planner's views, the planned grasp,
the robustness curves."""
from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from .robustness import AXES
from dyngrasp.sim import actions


def overhead_extent(camera) -> list[float]:
    """``imshow`` extent (m, table frame at the table top) of the overhead camera's image."""
    hx = camera.width / 2 / camera.focal_px * camera.height
    hy = camera.height_px / 2 / camera.focal_px * camera.height
    return [-hx, hx, -hy, hy]


def views_figure(frame, view, camera, plan=None, reference=None, zoom: float = 0.08):
    """The real camera's depth, the planner's reprojected view (with the planned grasp) and,
    on the twin, the simulation's own overhead image (the overhead views ``zoom`` m around the
    perceived centroid when there is a plan)."""
    n = 3 if reference is not None else 2
    fig, axes = plt.subplots(1, n, figsize=(4.2 * n, 3.4))
    d = np.where(frame.depth > 0, frame.depth, np.nan)
    im = axes[0].imshow(d, cmap="viridis")
    axes[0].set_title(f"camera depth ({frame.intrinsics.width} x {frame.intrinsics.height}), m", fontsize=9)
    fig.colorbar(im, ax=axes[0], fraction=0.046)
    ext = overhead_extent(camera)
    h = camera.height - view.depth
    im = axes[1].imshow(1000 * h, extent=ext, cmap="magma", vmin=0)
    axes[1].set_title("planner's view: height above the table [mm]", fontsize=9)
    fig.colorbar(im, ax=axes[1], fraction=0.046)
    if plan is not None:
        target = np.asarray(plan.centroid) + np.asarray(plan.action[:3])
        R = actions.hand_orientation(*plan.action[3:6])
        for ax in axes[1:]:
            ax.plot(*plan.centroid[:2], "c+", ms=10, label="perceived centroid")
            ax.plot(*target[:2], "wo", ms=5, label="grasp point")
            ax.annotate("", xy=target[:2] + 0.04 * R[:2, 1], xytext=target[:2],
                        arrowprops=dict(arrowstyle="->", color="w"))
        axes[1].legend(fontsize=7, loc="lower left")
    if reference is not None:
        im = axes[2].imshow(1000 * (camera.height - reference), extent=ext, cmap="magma", vmin=0)
        axes[2].set_title("simulation's overhead camera [mm]", fontsize=9)
        fig.colorbar(im, ax=axes[2], fraction=0.046)
    for ax in axes[1:]:
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        if plan is not None:
            ax.set_xlim(plan.centroid[0] - zoom, plan.centroid[0] + zoom)
            ax.set_ylim(plan.centroid[1] - zoom, plan.centroid[1] + zoom)
    fig.tight_layout()
    return fig


def robustness_figure(summary: dict):
    """Success of the twin against each perturbation's size (Wilson 95 % intervals)."""
    rob = summary["robustness"]
    axes_names = list(rob)
    cols = min(3, len(axes_names))
    rows = int(np.ceil(len(axes_names) / cols))
    fig, axs = plt.subplots(rows, cols, figsize=(3.6 * cols, 2.9 * rows), squeeze=False)
    ev = summary.get("evaluation_success_rate_same_placements")
    for ax, axis in zip(axs.ravel(), axes_names):
        lv = dict(sorted(rob[axis].items(), key=lambda kv: float(kv[0])))  # JSON keys come back as sorted text
        x = np.array([float(k) for k in lv])
        y = np.array([lv[k]["success_rate"] for k in lv], float)
        lo = np.array([lv[k]["ci95"][0] for k in lv], float)
        hi = np.array([lv[k]["ci95"][1] for k in lv], float)
        ax.errorbar(x, 100 * y, yerr=[100 * (y - lo), 100 * (hi - y)], fmt="o-", capsize=3, label="twin")
        if ev is not None:
            ax.axhline(100 * ev, color="0.4", ls="--", lw=1, label="evaluation path, same placements")
        ax.set_xlabel(AXES[axis][2], fontsize=8)
        ax.set_ylabel("held [%]")
        ax.set_ylim(0, 105)
        ax.grid(alpha=0.3)
    for ax in axs.ravel()[len(axes_names):]:
        ax.axis("off")
    axs.ravel()[0].legend(fontsize=7, loc="lower left")
    n = rob[axes_names[0]][next(iter(rob[axes_names[0]]))]["n"]
    fig.suptitle(f"Twin rehearsal: grasps held against what a real rig gets wrong ({n} trials per point)",
                 fontsize=10)
    fig.tight_layout()
    return fig
