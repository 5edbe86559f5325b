"""Saving figures reproducibly, and the small plots and plot data the stage notebooks share.

The paper's figures themselves are drawn by :mod:`dyngrasp.report.figures` in the ``figures`` stage,
from the plot data the stages save; this module is what the stages need, so that restyling a
paper figure re-runs the ``figures`` stage only. Figures are saved at 150 dpi or more.
"""
from __future__ import annotations

import json
import math
import os
import textwrap
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from dyngrasp.report.words import readable

MIN_DPI = 150
CHECK_ENV = "DYNGRASP_CHECK_FIGURES"
"""``raise``: :func:`save_figure` refuses a figure whose texts overlap (the test suite sets it);
a file path: it appends each such figure there as a JSON line; unset: no check."""


class FigureLayoutError(ValueError):
    """A figure whose texts overlap (titles, labels, tick labels, legends, annotations)."""


def _in_view(tick, lo, hi) -> bool:
    lo, hi = min(lo, hi), max(lo, hi)
    span = hi - lo
    return lo - 1e-9 * span <= tick.get_loc() <= hi + 1e-9 * span


def drawn_texts(fig) -> list:
    """The texts a figure draws: every visible, non-empty text artist, tick labels only where their
    tick is inside the view and the axis is shown."""
    from matplotlib.text import Text

    ticks, shown = set(), []
    for ax in fig.axes:
        for axis, lim in ((ax.xaxis, ax.get_xlim()), (ax.yaxis, ax.get_ylim())):
            for t in axis.get_major_ticks() + axis.get_minor_ticks():
                ticks.update((id(t.label1), id(t.label2)))
                if ax.axison and axis.get_visible() and _in_view(t, *lim):
                    shown += [lab for lab in (t.label1, t.label2) if lab.get_visible()]
    others = [t for t in fig.findobj(Text) if id(t) not in ticks]
    return [t for t in others + shown if t.get_visible() and t.get_text().strip()
            and (t.axes is None or t.axes.get_visible())]


def text_overlaps(fig, tol_px: float = 1.0) -> list[tuple[str, str]]:
    """Pairs of drawn texts whose bounding boxes overlap by more than ``tol_px`` pixels each way."""
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    boxes = [(t.get_text().strip().replace("\n", " "), t.get_window_extent(r)) for t in drawn_texts(fig)]
    out = []
    for i, (a, ba) in enumerate(boxes):
        for b, bb in boxes[i + 1:]:
            w = min(ba.x1, bb.x1) - max(ba.x0, bb.x0)
            h = min(ba.y1, bb.y1) - max(ba.y0, bb.y0)
            if w > tol_px and h > tol_px:
                out.append((a[:60], b[:60]))
    return out


def check_layout(fig, path) -> None:
    """Apply the :data:`CHECK_ENV` check to ``fig`` about to be saved as ``path``."""
    mode = os.environ.get(CHECK_ENV)
    if not mode:
        return
    pairs = text_overlaps(fig)
    if not pairs:
        return
    if mode == "raise":
        shown = "; ".join(f"{a!r} / {b!r}" for a, b in pairs[:6])
        raise FigureLayoutError(f"{path}: {len(pairs)} overlapping text pairs: {shown}")
    with open(mode, "a") as f:
        f.write(json.dumps({"figure": str(path), "overlaps": pairs}) + "\n")


def save_figure(fig, path: str | Path, dpi: int = MIN_DPI) -> Path:
    """Write ``fig`` as a PNG whose bytes depend only on its content (at least 150 dpi); with
    :data:`CHECK_ENV` set, its texts are checked for overlaps first (:func:`text_overlaps`)."""
    if dpi < MIN_DPI:
        raise ValueError(f"figures are saved at {MIN_DPI} dpi or more, got {dpi}")
    check_layout(fig, path)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi, metadata={"Software": None}, bbox_inches="tight", pad_inches=0.05)
    return path


def close(fig) -> None:
    plt.close(fig)


def scale_bar(ax, px_per_m: float | None, length_m: float = 0.05, color: str = "w") -> None:
    """A ``length_m`` scale bar in the lower left of an image axis."""
    if not px_per_m or not math.isfinite(px_per_m):
        return
    h = ax.get_ylim()[0]
    n = length_m * px_per_m
    x0, y0 = 0.06 * ax.get_xlim()[1], 0.92 * h
    ax.plot([x0, x0 + n], [y0, y0], color=color, lw=3, solid_capstyle="butt")
    ax.text(x0 + n / 2, y0 - 0.03 * h, f"{100 * length_m:.0f} cm", color=color, ha="center", va="bottom",
            fontsize=7)


def quality_histogram(df: pd.DataFrame, kinds, threshold: float, bins=np.linspace(-1, 1, 41)) -> pd.DataFrame:
    """Plot data of Figure 4C: counts of Q per object type (and ``all``) in fixed bins, with the
    success threshold on Q."""
    rows = []
    for kind in list(kinds) + ["all"]:
        q = df["Q"] if kind == "all" else df.loc[df["object_type"] == kind, "Q"]
        counts, edges = np.histogram(q, bins=bins)
        rows += [{"object_type": kind, "bin_lo": float(a), "bin_hi": float(b), "count": int(c),
                  "threshold": float(threshold)}
                 for a, b, c in zip(edges[:-1], edges[1:], counts)]
    return pd.DataFrame(rows)


def heatmap_grid(cells: pd.DataFrame) -> pd.DataFrame:
    """Success rate per cell (rows y, columns x, metres) from per-cell trial counts."""
    c = cells.assign(rate=cells["successes"] / cells["trials"])
    return c.pivot(index="y_m", columns="x_m", values="rate").sort_index().sort_index(axis=1)


def panel_grid(panels: dict, ncols: int | None = None, title: str = "", label=None):
    """Rendered panels side by side (for a stage notebook's inline view), each with its
    scale bar when its metadata has ``px_per_m``; ``label(name, meta)`` gives each title."""
    items = list(panels.items())
    ncols = ncols or max(len(items), 1)
    nrows = max(math.ceil(len(items) / ncols), 1)
    fig, axes = plt.subplots(nrows, ncols, figsize=(3.3 * ncols, 2.8 * nrows), squeeze=False)
    for ax in axes.ravel():
        ax.set_axis_off()
    for ax, (name, (img, meta)) in zip(axes.ravel(), items):
        ax.imshow(img)
        scale_bar(ax, meta.get("px_per_m"))
        ax.set_title(label(name, meta) if label else name, fontsize=8)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig


def reliability(curves: dict, title: str = ""):
    """Reliability diagram: observed success rate against the predicted score, per model
    (``curves``: label -> ``training.calibration`` table)."""
    fig, ax = plt.subplots(figsize=(4.8, 4.2))
    ax.plot([0, 1], [0, 1], "k--", lw=1, label="perfectly calibrated")
    for (label, c), style in zip(curves.items(), ("o-", "s--", "^-.")):
        ok = c["n"] > 0
        ax.plot(c.loc[ok, "mean_predicted"], c.loc[ok, "observed"], style, label=label)
    ax.set(xlabel="predicted score", ylabel="observed success rate", xlim=(0, 1), ylim=(0, 1))
    # beside the axes, where it covers no bin whatever the curves
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    ax.grid(alpha=0.3)
    if title:
        ax.set_title(title, fontsize=9)
    return fig


def draw_spread_figure(spread: dict, labels: dict | None = None, wrap: int = 16):
    """Each method's success rate in every candidate draw (``evaluation.draw_spread``'s summary):
    the reported draw as a black diamond, the further draws as dots, one colour per set;
    ``labels`` maps method names to the axis labels (a method without one: its name in words),
    wrapped at ``wrap`` characters so that neighbouring tick labels do not overlap."""
    methods = list(spread["methods"])
    labels = {m: textwrap.fill((labels or {}).get(m, readable(m)), wrap, break_on_hyphens=False) for m in methods}
    fig, ax = plt.subplots(figsize=(6, 2.8))
    for i, m in enumerate(methods):
        for j, (w, v) in enumerate(spread["methods"][m].items()):
            r = np.asarray(v["rates"], float)
            ax.plot(np.full(len(r) - 1, i + 0.2 * j), r[1:], "o", color=f"C{j}", alpha=0.6,
                    label=f"{w}, further draws" if i == 0 else None)
            ax.plot([i + 0.2 * j], r[:1], "D", color="k", label="reported draw" if i == j == 0 else None)
    ax.set_xticks(range(len(methods)), [labels[m] for m in methods], rotation=15, fontsize=8)
    ax.set_ylabel("success rate")
    ax.set_ylim(0, 1)
    ax.legend(fontsize=8)
    ax.set_title(f"{spread['draws']} candidate draws on the same placements and pushes", fontsize=9)
    return fig
