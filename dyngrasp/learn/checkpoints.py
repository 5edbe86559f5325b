"""Checkpoints: a network's weights with its architecture, training schedule and input view, loaded safely
(``torch.load(..., weights_only=True)``)."""
from __future__ import annotations

from dataclasses import asdict
from pathlib import Path

import torch
from torch import nn
from dyngrasp.infra.io import atomic_path
from dyngrasp.learn.schedule import TrainConfig
from dyngrasp.learn import nets
from dyngrasp.learn.schedule import set_determinism


CHECKPOINT_VERSION = 2  # 2: the input view is saved with the weights; ensembles


ARCHS = {"GSNN": nets.GSNN, "DGQNN": nets.DGQNN, "DGQNNEnsemble": nets.DGQNNEnsemble}


class CheckpointError(ValueError):
    """A checkpoint that does not match the network it is loaded into."""


def new_model(arch: str, cfg: TrainConfig) -> nn.Module:
    """A freshly initialised network, its weights drawn from ``cfg.seed`` (reproducible)."""
    if arch not in ARCHS:
        raise ValueError(f"unknown architecture {arch!r}; expected one of {', '.join(ARCHS)}")
    set_determinism(cfg.seed, cfg.threads)
    return ARCHS[arch](dropout=cfg.dropout, view_cell_m=cfg.view_cell_m)


def save_checkpoint(path: str | Path, model: nn.Module, train_cfg: TrainConfig, extra: dict | None = None) -> Path:
    arch = type(model).__name__
    if arch not in ARCHS:
        raise ValueError(f"unknown architecture {arch}")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    payload = {"version": CHECKPOINT_VERSION, "arch": arch,
               "state_dict": {k: v.detach().clone() for k, v in model.state_dict().items()},
               "train_config": asdict(train_cfg), "extra": extra or {},
               "init": model.init_kwargs() if hasattr(model, "init_kwargs") else {}}
    # torch.save records its file's name, less the extension, in the archive: "<name>.tmp" keeps the
    # bytes those of a file saved as <name> (the default temporary name would change them)
    with atomic_path(path, tmp=path.with_suffix(path.suffix + ".tmp")) as tmp:
        torch.save(payload, tmp)
    return path


def load_checkpoint(path: str | Path, arch: str | None = None) -> tuple[nn.Module, dict]:
    """Load a checkpoint safely (``weights_only=True``); returns (model, payload)."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"checkpoint not found: {path}")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:
        raise CheckpointError(f"{path}: not a readable dyngrasp checkpoint ({type(exc).__name__}: {exc})") from exc
    if not isinstance(payload, dict) or "state_dict" not in payload or "arch" not in payload:
        raise CheckpointError(f"{path}: not a dyngrasp checkpoint (no arch/state_dict)")
    if payload.get("version") != CHECKPOINT_VERSION:
        raise CheckpointError(f"{path}: checkpoint version {payload.get('version')} != {CHECKPOINT_VERSION}")
    if arch is not None and payload["arch"] != arch:
        raise CheckpointError(f"{path}: holds a {payload['arch']}, expected a {arch}")
    if payload["arch"] not in ARCHS:
        raise CheckpointError(f"{path}: unknown architecture {payload['arch']!r}")
    init = payload.get("init") or {}
    if not isinstance(init, dict) or any(k not in ("n_members",) for k in init):
        raise CheckpointError(f"{path}: unexpected constructor arguments {init!r}")
    model = ARCHS[payload["arch"]](dropout=float(payload.get("train_config", {}).get("dropout", 0.5)), **init)
    try:
        model.load_state_dict(payload["state_dict"], strict=True)
    except RuntimeError as exc:
        raise CheckpointError(f"{path}: weights do not match the {payload['arch']} network: {exc}") from exc
    model.eval()
    return model, payload
