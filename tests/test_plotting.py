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
