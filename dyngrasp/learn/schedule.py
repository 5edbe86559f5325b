"""Training schedules (paper Table 2: SGD with momentum, cross-entropy) and deterministic torch set-up."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from dyngrasp.sim import perception


@dataclass
class TrainConfig:
    """Optimiser settings (paper Table 2 gives the defaults per network)."""

    lr: float
    batch_size: int
    epochs: int
    momentum: float
    dropout: float = 0.5
    seed: int = 0
    threads: int = 2
    view_cell_m: float = 0.0  # input image: 0 the pooled depth image, else the canonical view's cell [m]
    class_weight: str = "none"  # "balanced": cross-entropy weights n / (K n_c) of the training split
    members: int = 1  # DGQNN ensemble size (members seeded seed, seed + 1, ...)
    kappa: float = 1.0  # an ensemble scores mean - kappa * std of its members
    flip_augment: bool = False  # image-only models: random left-right / up-down flips of each training image

    def __post_init__(self):
        if not self.lr > 0:
            raise ValueError(f"learning rate must be positive, got {self.lr}")
        for k in ("batch_size", "epochs", "threads"):
            v = getattr(self, k)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
                raise ValueError(f"{k} must be a positive integer, got {v!r}")
        if not 0 <= self.momentum < 1:
            raise ValueError(f"momentum must be in [0, 1), got {self.momentum}")
        if not 0 <= self.dropout < 1:
            raise ValueError(f"dropout must be in [0, 1), got {self.dropout}")
        if self.view_cell_m and not any(np.isclose(self.view_cell_m, c) for c in perception.VIEW_CELLS_M):
            raise ValueError(f"view_cell_m must be 0 or one of {perception.VIEW_CELLS_M}, got {self.view_cell_m}")
        if self.class_weight not in ("none", "balanced"):
            raise ValueError(f"class_weight must be 'none' or 'balanced', got {self.class_weight!r}")
        if isinstance(self.members, bool) or not isinstance(self.members, (int, np.integer)) or self.members < 1:
            raise ValueError(f"members must be a positive integer, got {self.members!r}")
        if not self.kappa >= 0:
            raise ValueError(f"kappa must be >= 0, got {self.kappa}")

    @classmethod
    def from_params(cls, params: dict, key: str) -> "TrainConfig":
        """The schedule of ``params["train"][key]``; a bad value raises ValueError naming the key."""
        try:
            t = params["train"][key]
            return cls(lr=float(t["lr"]), batch_size=int(t["batch_size"]), epochs=int(t["epochs"]),
                       momentum=float(t["momentum"]), dropout=float(t["dropout"]),
                       seed=int(params["train"]["seed"]), threads=int(params["train"]["threads"]),
                       view_cell_m=float(t.get("view_cell_m", 0.0)),
                       class_weight=str(t.get("class_weight", "none")), members=int(t.get("members", 1)),
                       kappa=float(t.get("kappa", 1.0)), flip_augment=bool(t.get("flip_augment", False)))
        except (KeyError, TypeError, ValueError) as exc:
            raise ValueError(f"params: train.{key}: {exc}") from exc


GSNN_TABLE2 = TrainConfig(lr=0.01, batch_size=64, epochs=30, momentum=0.5, dropout=0.5)


DGQNN_TABLE2 = TrainConfig(lr=0.0001, batch_size=100, epochs=100, momentum=0.9, dropout=0.5)


def set_determinism(seed: int, threads: int) -> torch.Generator:
    torch.manual_seed(seed)
    torch.set_num_threads(threads)
    torch.use_deterministic_algorithms(True)
    return torch.Generator().manual_seed(seed)
