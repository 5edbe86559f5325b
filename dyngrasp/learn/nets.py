"""The two networks: GSNN (gesture selection) and DGQNN (dynamic grasp quality).

Input contract (both networks)
------------------------------
* ``depth``: 32 x 24 images, shape (N, 24, 32), of one of two kinds, which the network's
  ``view_cell_m`` buffer (saved with the weights) names:

  - ``view_cell_m == 0``: the paper's pooled overhead depth image, metric depth [m] as produced
    by :func:`dyngrasp.sim.perception.pool_depth` (world frame, 1 cm per pixel, row 0 = +y);
  - ``view_cell_m > 0``: the **canonical view**, the object's height above the table [m] in the
    frame centred on the perceived centroid and turned by ``phi0``, at ``view_cell_m`` per pixel
    (:func:`dyngrasp.sim.perception.canonical_view`).

  The networks normalise internally with statistics of their training split (``depth_mean``,
  ``depth_std`` buffers): ``(depth - mean) / std``. :func:`image_for` makes either kind.
* DGQNN ``actions``: (N, 7) grasp actions ``(x, y, z, psi, theta, dphi, q)`` in m and rad, with
  the yaw given relative to the perceived ``phi0`` (``dphi = phi - phi0``); with a canonical
  view the offsets ``(x, y)`` are expressed in the canonical frame too (:func:`action_input`).
  Plus the gesture as an integer class (N,) in the order of :data:`dyngrasp.sim.gestures.GESTURES`.
  The action is normalised with the training split's per-feature mean and std (buffers).
* Outputs are logits; :meth:`predict` returns probabilities: GSNN (N, 3) over the gestures,
  DGQNN (N,) the probability that the grasp succeeds.
"""
from __future__ import annotations

import numpy as np
import torch
from torch import nn

from dyngrasp.sim import perception
from dyngrasp.sim.gestures import GESTURES

IMAGE_SHAPE = (24, 32)
N_ACTION = 7
N_GESTURES = len(GESTURES)


class _Normalised(nn.Module):
    """Holds input normalisation statistics as buffers (saved in the state_dict)."""

    def __init__(self, n_action: int = 0, view_cell_m: float = 0.0):
        super().__init__()
        if view_cell_m and not any(np.isclose(view_cell_m, c) for c in perception.VIEW_CELLS_M):
            raise ValueError(f"view_cell_m must be 0 (pooled depth) or one of {perception.VIEW_CELLS_M}, "
                             f"got {view_cell_m}")
        self.register_buffer("view_cell_m", torch.tensor(float(view_cell_m), dtype=torch.float64))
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

    @property
    def view(self) -> float:
        """The input image's cell size [m]; 0: the pooled world-frame depth image."""
        return float(self.view_cell_m)

    def _img(self, depth: torch.Tensor) -> torch.Tensor:
        if depth.dim() != 3 or tuple(depth.shape[1:]) != IMAGE_SHAPE:
            raise ValueError(f"depth images must have shape (N, 24, 32), got {tuple(depth.shape)}")
        return ((depth - self.depth_mean) / self.depth_std).unsqueeze(1)


class GSNN(_Normalised):
    """LeNet-5 style gesture classifier: 2 conv + pool stages, 3 fully connected layers."""

    n_classes = N_GESTURES  # output logits

    def __init__(self, dropout: float = 0.5, view_cell_m: float = 0.0):
        super().__init__(view_cell_m=view_cell_m)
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
        if self.training:  # eval() walks every submodule: only when needed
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

    n_classes = 2  # output logits: failure, success
    image_width = 48  # the image stream's features per image
    action_width = 64  # the action stream's

    def __init__(self, dropout: float = 0.5, view_cell_m: float = 0.0):
        super().__init__(N_ACTION, view_cell_m)
        self.image = nn.Sequential(
            nn.Conv2d(1, 8, 5, padding=2), nn.ReLU(), nn.MaxPool2d(2),    # 8 x 12 x 16
            nn.Conv2d(8, 16, 3, padding=1), nn.ReLU(), nn.MaxPool2d(2),   # 16 x 6 x 8
            nn.Flatten(), nn.Linear(16 * 6 * 8, self.image_width), nn.ReLU(),
        )
        self.action = nn.Sequential(
            nn.Linear(N_ACTION + N_GESTURES, self.action_width), nn.ReLU(),
            nn.Linear(self.action_width, self.action_width), nn.ReLU(),
        )
        self.head = nn.Sequential(
            nn.Linear(self.image_width + self.action_width, 96), nn.ReLU(), nn.Dropout(dropout), nn.Linear(96, self.n_classes),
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
        (The planner scores one image against many actions through
        :class:`dyngrasp.plan.scoring.CandidateScorer`, built from these weights.)
        """
        if self.training:  # eval() walks every submodule: only when needed
            self.eval()
        a = torch.as_tensor(np.asarray(actions, np.float32))
        g = torch.as_tensor(np.asarray(gesture, np.int64))
        d = torch.as_tensor(np.asarray(depth, np.float32))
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


class DGQNNEnsemble(nn.Module):
    """A few DGQNNs trained from different seeds, scored by a lower confidence bound.

    ``predict`` returns ``mean - kappa * std`` of the members' success probabilities: a
    candidate that only one member likes ranks below one they all agree on. With one member
    it is that member's probability. All members share one input view.
    """

    n_classes = 2

    def __init__(self, n_members: int = 3, dropout: float = 0.5, view_cell_m: float = 0.0, kappa: float = 1.0):
        super().__init__()
        if n_members < 1:
            raise ValueError(f"an ensemble needs at least one member, got {n_members}")
        self.members = nn.ModuleList(DGQNN(dropout, view_cell_m) for _ in range(n_members))
        self.register_buffer("kappa", torch.tensor(float(kappa)))

    @property
    def view(self) -> float:
        return self.members[0].view

    def init_kwargs(self) -> dict:
        return {"n_members": len(self.members)}

    def forward(self, depth, actions, gesture):
        """Mean logits of the members (training trains members one by one, not this)."""
        return torch.stack([m(depth, actions, gesture) for m in self.members]).mean(0)

    @torch.no_grad()
    def member_probs(self, depth, actions, gesture) -> np.ndarray:
        """(n_members, N) success probabilities."""
        return np.stack([m.predict(depth, actions, gesture) for m in self.members])

    @torch.no_grad()
    def predict(self, depth, actions, gesture) -> np.ndarray:
        p = self.member_probs(depth, actions, gesture)
        if len(p) == 1:
            return p[0]
        return p.mean(0) - float(self.kappa) * p.std(0)


def image_for(net: nn.Module, pooled: np.ndarray, canonical: np.ndarray) -> np.ndarray:
    """The input image (24, 32) of ``net`` from the pooled depth image and the canonical map."""
    return pooled if not net.view else perception.canonical_view(canonical, net.view)


def action_input(actions: np.ndarray, phi0, canonical: bool) -> np.ndarray:
    """Network actions (N, 7) float32 from actions with absolute yaw ``phi`` (N, 7) about the
    perceived centroid: ``dphi = phi - phi0`` and, for a canonical view, the offsets (x, y)
    turned into the canonical frame. ``phi0`` is a scalar or one value per row."""
    a = np.array(actions, np.float64, copy=True, ndmin=2)
    phi0 = np.broadcast_to(np.asarray(phi0, float), (len(a),))
    a[:, 5] -= phi0
    if canonical:
        a[:, :2] = perception.rotate_xy(a[:, :2], phi0)
    return a.astype(np.float32)


def n_parameters(net: nn.Module) -> int:
    return int(sum(p.numel() for p in net.parameters()))
