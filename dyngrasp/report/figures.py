"""The paper's figures (2, 4C, 4E, 6, 7, 9 and Table 3), drawn from saved plot data.

Every stage that computes a paper-figure analogue saves its plot data (CSV/JSON under
``metrics/`` or ``plots/``, rendered images as PNG panels, see :func:`dyngrasp.sim.render.save_panels`);
the ``figures`` stage (``notebooks/06_figures.ipynb``) draws them with the functions here. No
stage before it imports this module, so restyling a figure re-runs the ``figures`` stage only,
never a simulation. Saving and the small shared plots are in :mod:`dyngrasp.report.plotting`.

Conventions: 150 dpi or more, labelled axes with units, rate axes from 0, the paper's value
marked where it has one (from :mod:`dyngrasp.report.published`).
"""
from __future__ import annotations

import math
import textwrap

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from dyngrasp.report import published
from dyngrasp.report.plotting import heatmap_grid, scale_bar
from dyngrasp.report.words import readable

GESTURE_ORDER = ("medium_wrap", "power", "precision")


# --------------------------------------------------------------------------- Figure 2

def fig2(hand_panels: dict, grasp_panels: dict | None = None):
    """Figure 2: each gesture at q = 1 (empty hand) beside a box, a sphere and a cylinder
    grasped in that gesture (lifted 30 cm), each picture with a 5 cm scale bar."""
    grasp_panels = grasp_panels or {}
    shapes = ("box", "sphere", "cylinder")
    fig, axes = plt.subplots(len(GESTURE_ORDER), 1 + len(shapes), figsize=(12, 8.4), squeeze=False)
    for i, g in enumerate(GESTURE_ORDER):
        empty = [(img, m) for name, (img, m) in hand_panels.items() if m.get("gesture") == g]
        ax = axes[i, 0]
        if empty:
            img, meta = empty[0]
            ax.imshow(img)
            scale_bar(ax, meta.get("px_per_m"))
        ax.set_xticks([]); ax.set_yticks([])
        ax.set_ylabel(readable(g), fontsize=11)
        if i == 0:
            ax.set_title("empty hand, q = 1", fontsize=9)
        for j, shape in enumerate(shapes):
            ax = axes[i, 1 + j]
            ax.set_xticks([]); ax.set_yticks([])
            hit = grasp_panels.get(f"{g}_{shape}")
            if hit is None:
                ax.text(0.5, 0.5, "not rendered", ha="center", va="center", transform=ax.transAxes)
                continue
            img, m = hit
            ax.imshow(img)
            scale_bar(ax, m.get("px_per_m"))
            ext = m.get("extents_m") or []
            sizes = " x ".join(f"{100 * e:.1f}" for e in ext) + " cm" if ext else ""
            outcome = (f"held after lift and pushes (try {m.get('tries_used')})" if m.get("success")
                       else f"not held in {m.get('tries_used')} tries")
            ax.set_title(f"{shape} {sizes}\n{outcome}, q = {m.get('q', float('nan')):.2f}", fontsize=8)
    fig.suptitle("Figure 2 analogue: the three gestures and objects grasped in each", fontsize=12)
    fig.tight_layout()
    return fig


# --------------------------------------------------------------------------- Figure 4

def fig4c(hist: pd.DataFrame):
    """Figure 4C: how rare good grasps are (Q of uniformly sampled actions per type)."""
    threshold = float(hist["threshold"].iloc[0])
    kinds = list(dict.fromkeys(hist["object_type"]))
    ncol = 4
    nrow = math.ceil(len(kinds) / ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(14, 3.1 * nrow), sharex=True, squeeze=False)
    for ax in axes.ravel()[len(kinds):]:
        ax.set_visible(False)
    for ax, kind in zip(axes.ravel(), kinds):
        h = hist[hist["object_type"] == kind]
        ax.bar(h["bin_lo"], h["count"], width=h["bin_hi"] - h["bin_lo"], align="edge",
               color="tab:gray" if kind == "all" else "tab:blue")
        ax.axvline(threshold, color="r", ls="--", lw=1)
        n = int(h["count"].sum())
        ok = int(h.loc[h["bin_lo"] >= threshold, "count"].sum())
        low = h.iloc[int(np.argmin(h["bin_lo"].to_numpy()))]  # the lowest bin: Q = -1, the object not held
        ax.text(0.42, 0.85, f"{100 * low['count'] / max(n, 1):.0f} % at Q = -1 (not held)", transform=ax.transAxes,
                fontsize=8)
        ax.set_title(f"{kind} (n = {n}, {100 * ok / max(n, 1):.1f} % above the threshold)", fontsize=9)
        ax.set_xlabel("grasp quality Q")
        ax.set_ylabel("grasps")
        ax.tick_params(labelbottom=True)
    fig.suptitle("Figure 4C analogue: Q of uniformly sampled actions (dashed: success threshold; linear counts)")
    fig.tight_layout()
    return fig


def fig4e(cells: pd.DataFrame, prism: dict):
    """Figure 4E: success rate over the x-y grid, with the prism's outline, the perceived
    centroid, this run's best cell and the paper's best cell (dyngrasp/report/published.yaml)."""
    grid = heatmap_grid(cells)
    xs, ys = 100 * grid.columns.to_numpy(), 100 * grid.index.to_numpy()
    step = float(np.diff(xs).min()) if len(xs) > 1 else 1.0
    ext = [xs.min() - step / 2, xs.max() + step / 2, ys.min() - step / 2, ys.max() + step / 2]
    fig, ax = plt.subplots(figsize=(7.2, 5.6))
    im = ax.imshow(grid.values, origin="lower", extent=ext, cmap="magma", vmin=0, vmax=1)
    face = np.asarray(prism["resting_face_xy_m"]) * 100
    ax.fill(face[:, 0], face[:, 1], fill=False, ec="c", lw=1.5, label="prism: face on the table")
    ridge = np.asarray(prism["ridge_xy_m"]) * 100
    if len(ridge) >= 2:
        ax.plot(ridge[:, 0], ridge[:, 1], "c:", lw=1.5, label="prism: top ridge")
    ax.plot(0, 0, "c+", ms=14, mew=2, label="perceived centroid")
    iy, ix = np.unravel_index(np.nanargmax(grid.values), grid.shape)
    ax.plot(xs[ix], ys[iy], "gs", mfc="none", ms=12, mew=2,
            label=f"best cell here ({xs[ix]:.1f}, {ys[iy]:.1f}) cm: {grid.values[iy, ix]:.2f}")
    px, py = 100 * np.asarray(published.value("heatmap_best_cell_m"))
    ax.plot(px, py, "w*", ms=14, mec="k", label=f"paper's best cell ({px:.1f}, {py:.1f}) cm")
    ax.set_xlim(min(ext[0], face[:, 0].min() - 0.5), max(ext[1], face[:, 0].max() + 0.5))
    ax.set_ylim(min(ext[2], face[:, 1].min() - 0.5), max(ext[3], face[:, 1].max() + 0.5))
    ax.set_xlabel("x [cm] (hand reference point from the perceived centroid)")
    ax.set_ylabel("y [cm]")
    ax.set_aspect("equal")
    trials = int(cells["trials"].max())
    fig.colorbar(im, ax=ax, label=f"success rate ({trials} randomised trials per cell)")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.13), fontsize=7, ncol=2)
    ax.set_title(f"Figure 4E analogue: prism, phi0 = {prism['phi0']:.2f} rad, {step:.1f} cm grid\n"
                 f"z = {100 * prism['z_m']:.1f} cm, psi = {prism['psi']:g}, theta = {prism['theta']:g}, "
                 f"phi = {prism['phi']:g} rad, q = {prism['q']:g}", fontsize=9)
    return fig


# --------------------------------------------------------------------------- Figure 6

def fig6(gsnn_hist: pd.DataFrame, dgqnn_hist: pd.DataFrame, table2_hist: pd.DataFrame | None,
         times: dict, baselines: dict):
    """Figure 6: the training losses against epochs and against wall time (the paper: about
    10 min), the 3-class GSNN and the binary DGQNN on separate axes, and the validation
    accuracy against the majority-class baseline of each.

    ``times``: cumulative training seconds per epoch, keys ``gsnn``, ``dgqnn`` (and
    ``table2``); ``baselines``: majority-class validation accuracy, keys ``gsnn``, ``dgqnn``.
    """
    paper_s = float(published.value("dgqnn_training_time_s"))
    fig, axes = plt.subplots(2, 3, figsize=(15, 7.2))
    runs = [("GSNN (3 classes)", gsnn_hist, times.get("gsnn"), "tab:blue", axes[0]),
            ("DGQNN (binary)", dgqnn_hist, times.get("dgqnn"), "tab:orange", axes[1])]
    for title, h, t, color, row in runs:
        row[0].plot(h["epoch"], h["train_loss"], color=color, label="train")
        row[0].plot(h["epoch"], h["val_loss"], color=color, ls="--", label="validation")
        if t is not None and len(t) == len(h):
            tm = np.asarray(t) / 60.0
            row[1].plot(tm, h["train_loss"], color=color, label="train")
            row[1].plot(tm, h["val_loss"], color=color, ls="--", label="validation")
        row[2].plot(h["epoch"], h["val_accuracy"], color=color, label="validation accuracy")
        key = "gsnn" if title.startswith("GSNN") else "dgqnn"
        if key in baselines:
            row[2].axhline(baselines[key], color="k", ls=":", lw=1,
                           label=f"majority class: {baselines[key]:.3f}")
        row[0].set(xlabel="epoch", ylabel="cross-entropy", title=f"{title}: loss per epoch")
        row[1].set(xlabel="training wall time [min] (this CPU)", ylabel="cross-entropy",
                   title=f"{title}: loss against wall time")
        row[2].set(xlabel="epoch", ylabel="validation accuracy", ylim=(0, 1.02), title=f"{title}: accuracy")
    if table2_hist is not None and len(table2_hist):
        axes[1, 0].plot(table2_hist["epoch"], table2_hist["val_loss"], color="tab:gray", ls="-.",
                        label="validation, Table 2 schedule")
        t2 = times.get("table2")
        if t2 is not None and len(t2) == len(table2_hist):
            axes[1, 1].plot(np.asarray(t2) / 60.0, table2_hist["val_loss"], color="tab:gray", ls="-.",
                            label="validation, Table 2 schedule")
    # the paper's training time is the DGQNN's (it gives none for the GSNN)
    axes[1, 1].axvline(paper_s / 60.0, color="r", ls=":", lw=1, label=f"paper: about {paper_s / 60:.0f} min (GPU)")
    for ax in axes.ravel():
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
        ax.xaxis.set_major_locator(plt.MaxNLocator(5))  # a short run's minutes are fractions: few labelled ticks
    fig.suptitle("Figure 6 analogue: training curves (the DGQNN: first member of the planner's ensemble)")
    fig.tight_layout()
    return fig


# --------------------------------------------------------------------------- Figure 7

def fig7(panels: dict, trials: pd.DataFrame):
    """Figure 7: one successful grasp per gesture (precision included) and a thin object,
    closed and lifted (A-C; the best trial of any test set, named in its title), and the analogue of 7D: Q1 of the executed grasps per gesture on
    the YCB objects, ours (after the lift) against the static planner executed the same way, and the
    static planner's planned Q1 apart (right of the dashed line)."""
    order = [*GESTURE_ORDER, "card"]
    letters = dict(zip(order, "ABCE"))  # D is the Q1 panel
    # every panel of the paper's figure, one without a trial to show saying so
    picks = sorted(set(order) | {m["pick"] for _, m in panels.values()},
                   key=lambda p: order.index(p) if p in order else len(order))
    ours_all = trials[(trials["method"] == "ours") & trials["gesture"].notna()] if "method" in trials else trials.iloc[:0]
    n = max(len(picks), 1)
    fig = plt.figure(figsize=(3.3 * (n + 1.6), 6.0))
    gs = fig.add_gridspec(2, n + 2, width_ratios=[1] * n + [0.8, 0.8])
    for j, pick in enumerate(picks):
        for i, phase in enumerate(("close", "lifted")):
            ax = fig.add_subplot(gs[i, j])
            ax.set_xticks([]); ax.set_yticks([])
            hit = panels.get(f"{pick}_{phase}")
            if hit is None and not any(k.startswith(f"{pick}_") for k in panels):
                if i == 0:
                    what = "thin object" if pick == "card" else readable(pick)
                    k = int((ours_all["gesture"] == pick).sum()) if pick in GESTURE_ORDER else None
                    why = (f"ours chose it in {k} of {len(ours_all)} trials" if k is not None
                           else "no thin-object trial recorded")
                    ax.set_title(f"{letters.get(pick, '?')}: {what}\nno trial to show\n{why}", fontsize=8)
                ax.set_axis_off()
                continue
            if hit is None:
                ax.text(0.5, 0.5, "not lifted: nothing to show", ha="center", va="center", transform=ax.transAxes,
                        fontsize=8, color="0.4")
                continue
            img, m = hit
            ax.imshow(img)
            scale_bar(ax, m.get("px_per_m"))
            if i == 0:
                state = "held" if m.get("success") else f"best attempt, failed: {m.get('failure', '')}"
                what = (f"thin object ({readable(m.get('gesture', ''))})" if pick == "card"
                        else readable(m.get("gesture", "")))
                where = f" ({m['test_set']} set)" if m.get("test_set") else ""  # the best of any set: say which
                ax.set_title(f"{letters.get(pick, '?')}: {what}\n{readable(m.get('object', ''))}{where}\n{state}", fontsize=8)
            else:
                ax.set_title(f"lifted 30 cm; Q1 {m.get('q1_after_lift', float('nan')):.2f}, "
                             f"{m.get('n_contacts', 0)} contacts", fontsize=7)
    ax = fig.add_subplot(gs[:, n:])
    ycb = trials[trials["test_set"] == "ycb"] if "test_set" in trials else trials
    ours = ycb[(ycb["method"] == "ours") & ycb["gesture"].notna()]
    static = ycb[ycb["method"] == "static"]
    data, labels = [], []
    for g in GESTURE_ORDER:
        dg = ours[ours["gesture"] == g]
        d = dg["q1_after_lift"].dropna()
        if len(d):
            data.append(d.to_numpy()); labels.append(f"ours\n{readable(g)}\n(n={len(d)}){_held(dg, d)}")
    n_executed = len(data)
    never = [readable(g) for g in GESTURE_ORDER if not len(ours[ours["gesture"] == g]["q1_after_lift"].dropna())]
    if len(static):  # executed like ours (after the lift), and as planned: the two apart
        for col, what in (("q1_after_lift", "executed"), ("static_q1", "planned")):
            d = static[col].dropna() if col in static else pd.Series(dtype=float)
            if len(d):
                k = _held(static, d) if what == "executed" else ""
                data.append(d.to_numpy()); labels.append(f"static\n{what}\n(n={len(d)}){k}")
    if data:
        ax.boxplot(data, tick_labels=labels, showmeans=True)
        if len(data) > n_executed + 1:
            ax.axvline(len(data) - 0.5, color="0.6", lw=0.8, ls="--")  # planned Q1 is not comparable with executed
    paper_q1 = float(published.value("q1_ours"))
    ax.axhline(paper_q1, color="r", ls=":", lw=1, label=f"paper: mean Q1 {paper_q1:g} (YCB)")
    ax.set_ylabel("Ferrari-Canny Q1 per trial (0: not held)")
    ax.set_ylim(bottom=0)
    ax.tick_params(axis="x", labelsize=7)
    ax.legend(fontsize=7)
    ax.set_title("D: grasp quality on the 50 YCB test objects\n(executed: after the lift; right: as planned)"
                 + (f"\nours never chose {' or '.join(never)} here" if never else ""), fontsize=9)
    fig.suptitle("Figure 7 analogue: the planner's grasps (A-C, E) and their Q1 (D)")
    fig.tight_layout()
    return fig


def _held(rows: pd.DataFrame, q1: pd.Series) -> str:
    """An executed Q1 box's count of held trials: by the trial's outcome (``success``), not by Q1 > 0
    (a held grasp can have Q1 0); empty when ``rows`` has no outcome."""
    if "success" not in rows:
        return ""
    k = int(rows.loc[q1.index, "success"].astype(bool).sum())
    return "\nnone held" if k == 0 else f"\n{k} held" + (", Q1 0" if not np.any(q1.to_numpy() > 0) else "")


# --------------------------------------------------------------------------- Figure 9

def fig9(curve: pd.DataFrame, panels: dict, dynamic_q1: float | None, n_dynamic: int):
    """Figure 9: Q1 of the static grasp of the prism against the friction coefficient, the
    inclined-face analytic case, the sqrt(3)/3 threshold, our dynamic grasp's Q1 after the lift;
    the static and the dynamic grasp rendered (their friction stated)."""
    tan30 = float(published.value("prism_static_force_closure_mu"))
    paper_q1 = float(published.value("prism_dynamic_q1"))
    # the renders (4:3) as wide as their height allows, the legend under all three panels
    fig = plt.figure(figsize=(14, 4.4), layout="constrained")
    gs = fig.add_gridspec(1, 3, width_ratios=[1, 1.3, 1.3])
    ax = fig.add_subplot(gs[0])
    ax.plot(curve["mu"], curve["q1_inclined_faces"], "k--", label="4 contacts on the inclined faces")
    ax.plot(curve["mu"], curve["q1_static"], "o-", label="static planner, best grasp (planned contacts)")
    ax.axvline(tan30, color="grey", lw=0.8)
    top = max(float(np.nanmax(curve[["q1_inclined_faces", "q1_static"]].to_numpy())), paper_q1,
              dynamic_q1 or 0.0) * 1.25 + 1e-3
    ax.set_ylim(0, top)
    ax.annotate(r"$\mu = \sqrt{3}/3$", xy=(tan30, 0.3 * top), xytext=(-4, 0), textcoords="offset points",
                color="grey", fontsize=9, rotation=90, va="center", ha="right")
    mus = (panels.get("ours", (None, {}))[1] or {}).get("mu") or []
    if dynamic_q1 is not None and math.isfinite(dynamic_q1):
        # ours at the friction it was computed with: the simulation's per-contact mu (pads, phalanges, nails)
        if mus:
            mid = float(np.median(mus))
            ax.errorbar([mid], [dynamic_q1], xerr=[[mid - min(mus)], [max(mus) - mid]], fmt="s", color="C3", capsize=4,
                        label=f"ours (dynamic), after the lift: mean of {n_dynamic} held, at the simulation's mu "
                              f"{min(mus):.1f}-{max(mus):.1f}")
        else:
            ax.plot([], [], "s", color="C3", label=f"ours (dynamic): mean of {n_dynamic} held (no contact mu recorded)")
    ax.axhline(paper_q1, color="C3", ls=":", lw=1, label=f"paper: dynamic Q1 = {paper_q1:g}")
    ax.set_xlabel(r"friction coefficient $\mu$ (all contacts)")
    ax.set_ylabel("Ferrari-Canny Q1")
    ax.set_title("A: the prism lying on the table", fontsize=10)
    for k, name in enumerate(("static", "ours")):
        a = fig.add_subplot(gs[1 + k])
        a.set_axis_off()
        if name not in panels:
            continue
        img, m = panels[name]
        a.imshow(img)
        mus = m.get("mu", [])
        friction = (f"mu {min(mus):.2f}-{max(mus):.2f} (MuJoCo per contact)" if mus else "no contact")
        what = "B: static plan (kinematic closure)" if name == "static" else "C: ours after the lift"
        if "executed_success" in m:
            done = "held" if m["executed_success"] else f"not held ({m.get('executed_failure', '')})"
            what += f"\nexecuted: {done}"
        a.set_title(f"{what}\nQ1 {m.get('q1', 0.0):.3f}, {m.get('n_contacts', 0)} contacts, {friction}\n"
                    f"red: inward contact normals", fontsize=9)
    fig.legend(*ax.get_legend_handles_labels(), fontsize=8, loc="outside lower center", ncol=2)
    fig.suptitle("Figure 9 analogue: dynamic against static grasps of a triangular prism")
    return fig


# --------------------------------------------------------------------------- Table 3

TABLE3_HEADER_WRAP = 22
"""Table 3's column labels are wrapped at this many characters (the cells keep one line each)."""


def table3_figure(cells: list[list[str]], columns) -> plt.Figure:
    """Table 3 as an image (published and re-run rows in different shades)."""
    header = [textwrap.fill(c, TABLE3_HEADER_WRAP) for c in columns]
    n_head = max(h.count("\n") + 1 for h in header)
    fig, ax = plt.subplots(figsize=(17, 0.3 * (len(cells) + n_head)))
    ax.set_axis_off()
    # the header row as tall as its wrapped labels, every other row one line
    tab = ax.table(cellText=cells, colLabels=header, cellLoc="left", bbox=[0, 0, 1, 1])
    tab.auto_set_font_size(False)
    tab.set_fontsize(8)
    tab.auto_set_column_width(list(range(len(columns))))
    unit = 1.0 / (len(cells) + n_head)
    for (r, _), cell in tab.get_celld().items():
        cell.set_height(unit * (n_head if r == 0 else 1))
        if r == 0:
            cell.set_facecolor("#dddddd")
        elif "published" in cells[r - 1][1]:
            cell.set_facecolor("#fff3d6")
    ax.set_title("Table 3 analogue (shaded: the paper's published rows, not re-run)", fontsize=10)
    return fig
