"""Figures: saved reproducibly, and refused when their texts overlap."""
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402

from dyngrasp.report import plotting  # noqa: E402


def test_a_clean_figure_has_no_overlaps():
    fig, ax = plt.subplots(figsize=(4, 3))
    ax.plot([0, 1], [0, 1], label="line")
    ax.set(title="a title", xlabel="x [m]", ylabel="y [m]")
    ax.legend()
    assert plotting.text_overlaps(fig) == []
    plt.close(fig)


def test_overlapping_texts_are_found_and_refused(tmp_path, monkeypatch):
    fig, ax = plt.subplots(figsize=(4, 3))
    ax.set_title("a title")
    ax.text(0.5, 1.02, "a note on the title", transform=ax.transAxes, ha="center")
    assert ("a note on the title", "a title") in plotting.text_overlaps(fig)
    monkeypatch.setenv(plotting.CHECK_ENV, "raise")
    with pytest.raises(plotting.FigureLayoutError, match="a note on the title"):
        plotting.save_figure(fig, tmp_path / "f.png")
    assert not (tmp_path / "f.png").exists()
    log = tmp_path / "overlaps.jsonl"
    monkeypatch.setenv(plotting.CHECK_ENV, str(log))
    plotting.save_figure(fig, tmp_path / "f.png")  # logged, saved
    assert (tmp_path / "f.png").is_file() and "a title" in log.read_text()
    plt.close(fig)


def test_crowded_tick_labels_overlap_but_ticks_out_of_view_do_not_count():
    fig, ax = plt.subplots(figsize=(1.2, 2))
    ax.plot([0, 1e6], [0, 1])
    ax.set_xticks([0, 2.5e5, 5e5, 7.5e5, 1e6], ["0", "250000", "500000", "750000", "1000000"])
    assert plotting.text_overlaps(fig)
    ax.set_xlim(0.9e6, 1.1e6)  # one tick left in view
    assert plotting.text_overlaps(fig) == []
    plt.close(fig)


def test_draw_spread_figure_shows_every_draw_of_every_method():
    spread = {"draws": 3, "methods": {"ours": {"thin": {"rates": [0.5, 0.4, 0.45]}},
                                      "paper": {"thin": {"rates": [0.1, 0.2, 0.15]}}}}
    fig = plotting.draw_spread_figure(spread, {"ours": "ours (DGQNN)"})
    ax = fig.axes[0]
    assert [t.get_text() for t in ax.get_xticklabels()] == ["ours (DGQNN)", "paper"]
    ys = sorted(float(y) for line in ax.get_lines() for y in line.get_ydata())
    assert ys == sorted([0.5, 0.4, 0.45, 0.1, 0.2, 0.15])
    assert plotting.text_overlaps(fig) == []
    plotting.close(fig)


def test_fig7_q1_panel_counts_held_trials_by_outcome_not_by_q1():
    """A held grasp whose Q1 is 0 is held (its label says so); a gesture that held nothing says so."""
    import numpy as np
    import pandas as pd

    from dyngrasp.report import figures

    rows = [("ycb", "ours", "power", True, 0.3), ("ycb", "ours", "power", False, 0.0),
            ("ycb", "ours", "precision", True, 0.0), ("ycb", "ours", "medium_wrap", False, 0.0),
            ("ycb", "static", None, True, 0.2)]
    trials = pd.DataFrame(rows, columns=["test_set", "method", "gesture", "success", "q1_after_lift"])
    trials["static_q1"] = np.where(trials["method"] == "static", 0.25, np.nan)
    fig = figures.fig7({}, trials)
    labels = [t.get_text() for ax in fig.axes for t in ax.get_xticklabels()]
    assert "ours\nmedium wrap\n(n=1)\nnone held" in labels or "ours\nmedium_wrap\n(n=1)\nnone held" in labels
    assert any(t.startswith("ours\npower\n(n=2)\n1 held") and "Q1 0" not in t for t in labels)
    assert any(t.startswith("ours\nprecision\n(n=1)\n1 held, Q1 0") for t in labels)
    assert "static\nexecuted\n(n=1)\n1 held" in labels and "static\nplanned\n(n=1)" in labels
    plotting.close(fig)


def test_table3_figure_keeps_every_text_inside_its_cell():
    """Table 3's image: wrapped column labels and cell texts each fit in their cell (matplotlib's
    renderer gives both extents), so no label runs into its neighbour."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from dyngrasp.report import figures, results

    cells = [["ours (GSNN + DGQNN + CEM)", "re-run here (AMD EPYC, 2 cores)", "0.18 [0.16, 0.20]", "0.18", "/",
              "0.017 s", "78.8 % [74, 82] (n=400)", "51.2 % [40, 62] (n=80)"],
             ["paper (ours)", "published (not re-run)", "0.31", "/", "/", "0.41 s", "92.0 %", "100.0 %"]]
    fig = figures.table3_figure(cells, results.TABLE3_COLUMNS)
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    tab = fig.axes[0].tables[0]
    for (row, col), cell in tab.get_celld().items():
        box, text = cell.get_window_extent(r), cell.get_text().get_window_extent(r)
        assert text.width <= box.width + 1 and text.height <= box.height + 1, (row, col, cell.get_text().get_text())
    plt.close(fig)


def test_every_episode_phase_has_its_words():
    """report.words names every phase of the episode's schedule (a new phase needs its words)."""
    from dyngrasp.report import words
    from dyngrasp.sim.episode import schedule

    assert set(words.PHASE_WORDS) == set(schedule.PHASE_NAMES)
    assert words.readable("hold_lifted") == "held after the lift" and words.readable("medium_wrap") == "medium wrap"
