"""The two networks: GSNN (gesture selection) and DGQNN (dynamic grasp quality).

Input contract (both networks)
------------------------------
* ``depth``: pooled overhead depth images, shape (N, 24, 32), metric depth [m] as produced by
  :func:`dyngrasp.perception.pool_depth` (row 0 is the far side, +y). The networks normalise
  internally with statistics of their training split (``depth_mean``, ``depth_std`` buffers,
  saved with the weights): ``(depth - mean) / std``.
* DGQNN ``actions``: (N, 7) grasp actions ``(x, y, z, psi, theta, dphi, q)`` in m and rad, with
  the yaw given relative to the perceived ``phi0`` (``dphi = phi - phi0``), plus the gesture as
  an integer class (N,) in the order of :data:`dyngrasp.gestures.GESTURES`. The action is
  normalised with the training split's per-feature mean and std (buffers).
* Outputs are logits; :meth:`predict` returns probabilities: GSNN (N, 3) over the gestures,
  DGQNN (N,) the probability that the grasp succeeds.
"""
from __future__ import annotations

import numpy as np
import torch
from torch import nn

from .gestures import GESTURES

IMAGE_SHAPE = (24, 32)
N_ACTION = 7
N_GESTURES = len(GESTURES)


class _Normalised(nn.Module):
    """Holds input normalisation statistics as buffers (saved in the state_dict)."""

    def __init__(self, n_action: int = 0):
        super().__init__()
        self.register_buffer("depth_mean", torch.tensor(0.5))
        self.register_buffer("depth_std", torch.tensor(0.01))
        if n_action:
            self.register_buffer("action_mean", torch.zeros(n_action))
            self.register_buffer("action_std", torch.ones(n_action))

    def set_normalisation(self, depth: np.ndarray, actions: np.ndarray | None = None) -> None:
        """Compute the statistics from training data (depth (N, 24, 32), actions (N, 7))."""
        self.depth_mean.fill_(float(np.mean(depth)))
        self.depth_std.fill_(max(float(np.std(depth)), 1e-6))
        if actions is not None:
            self.action_mean.copy_(torch.as_tensor(actions.mean(axis=0), dtype=torch.float32))
            self.action_std.copy_(torch.as_tensor(np.maximum(actions.std(axis=0), 1e-6), dtype=torch.float32))

    def _img(self, depth: torch.Tensor) -> torch.Tensor:
        if depth.dim() != 3 or tuple(depth.shape[1:]) != IMAGE_SHAPE:
            raise ValueError(f"depth images must have shape (N, 24, 32), got {tuple(depth.shape)}")
        return ((depth - self.depth_mean) / self.depth_std).unsqueeze(1)


class GSNN(_Normalised):
    """LeNet-5 style gesture classifier: 2 conv + pool stages, 3 fully connected layers."""

    def __init__(self, dropout: float = 0.5):
        super().__init__()
        self.features = nn.Sequential(
            nn.Conv2d(1, 6, 5, padding=2), nn.ReLU(), nn.MaxPool2d(2),   # 6 x 12 x 16
            nn.Conv2d(6, 16, 5), nn.ReLU(), nn.MaxPool2d(2),             # 16 x 4 x 6
        )
        self.classifier = nn.Sequential(
            nn.Flatten(), nn.Linear(16 * 4 * 6, 120), nn.ReLU(), nn.Dropout(dropout),
            nn.Linear(120, 84), nn.ReLU(), nn.Linear(84, N_GESTURES),
        )

    def forward(self, depth: torch.Tensor) -> torch.Tensor:
        return self.classifier(self.features(self._img(depth)))

    @torch.no_grad()
    def predict(self, depth) -> np.ndarray:
        """Gesture probabilities (N, 3) for raw depth images (N, 24, 32) [m]."""
        self.eval()
        x = torch.as_tensor(np.asarray(depth, np.float32))
        return torch.softmax(self(x), dim=1).numpy()


class DGQNN(_Normalised):
    """GQ-CNN inspired two-stream quality network (~54k parameters).

    Image stream: 2 conv layers with pooling and a fully connected layer (GQ-CNN keeps most
    of its parameters in fully connected layers too); action stream: the normalised action
    and the gesture one-hot through 2 fully connected layers; merged by concatenation into 2
    fully connected layers ending in 2 logits (failure, success). The convolutions are kept
    narrow because they cost the CPU time (0.43 M multiply-adds per sample), the fully
    connected layers hold the parameters.
    """

    def __init__(self, dropout: float = 0.5):
        super().__init__(N_ACTION)
        self.image = nn.Sequential(
            nn.Conv2d(1, 8, 5, padding=2), nn.ReLU(), nn.MaxPool2d(2),    # 8 x 12 x 16
            nn.Conv2d(8, 16, 3, padding=1), nn.ReLU(), nn.MaxPool2d(2),   # 16 x 6 x 8
            nn.Flatten(), nn.Linear(16 * 6 * 8, 48), nn.ReLU(),
        )
        self.action = nn.Sequential(
            nn.Linear(N_ACTION + N_GESTURES, 64), nn.ReLU(), nn.Linear(64, 64), nn.ReLU(),
        )
        self.head = nn.Sequential(
            nn.Linear(48 + 64, 96), nn.ReLU(), nn.Dropout(dropout), nn.Linear(96, 2),
        )

    def forward(self, depth: torch.Tensor, actions: torch.Tensor, gesture: torch.Tensor) -> torch.Tensor:
        if actions.dim() != 2 or actions.shape[1] != N_ACTION:
            raise ValueError(f"actions must have shape (N, {N_ACTION}), got {tuple(actions.shape)}")
        a = (actions - self.action_mean) / self.action_std
        g = nn.functional.one_hot(gesture.long(), N_GESTURES).to(a.dtype)
        return self.head(torch.cat([self.image(self._img(depth)), self.action(torch.cat([a, g], 1))], 1))

    @torch.no_grad()
    def predict(self, depth, actions, gesture) -> np.ndarray:
        """Success probability (N,) for raw depth (N, 24, 32) [m], actions (N, 7), gestures (N,).

        A single image (24, 32) with many actions is broadcast: one image pass, N action passes.
        """
        self.eval()
        d = torch.as_tensor(np.asarray(depth, np.float32))
        a = torch.as_tensor(np.asarray(actions, np.float32))
        g = torch.as_tensor(np.asarray(gesture, np.int64))
        if d.dim() == 2:
            feat = self.image(self._img(d.unsqueeze(0))).expand(a.shape[0], -1)
        else:
            feat = self.image(self._img(d))
        if g.dim() == 0:
            g = g.expand(a.shape[0])
        if a.dim() != 2 or a.shape[1] != N_ACTION:
            raise ValueError(f"actions must have shape (N, {N_ACTION}), got {tuple(a.shape)}")
        an = (a - self.action_mean) / self.action_std
        oh = nn.functional.one_hot(g, N_GESTURES).to(an.dtype)
        logits = self.head(torch.cat([feat, self.action(torch.cat([an, oh], 1))], 1))
        return torch.softmax(logits, dim=1)[:, 1].numpy()


def n_parameters(net: nn.Module) -> int:
    return int(sum(p.numel() for p in net.parameters()))
