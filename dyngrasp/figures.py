"""Saving figures reproducibly: PNG with fixed metadata (no software version, no timestamp)."""
from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt


def save_figure(fig, path: str | Path, dpi: int = 100) -> Path:
    """Write ``fig`` as a PNG whose bytes depend only on its content."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi, metadata={"Software": None}, bbox_inches="tight", pad_inches=0.05)
    return path


def close(fig) -> None:
    plt.close(fig)
