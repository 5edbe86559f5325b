"""The DGQNN as the planner evaluates it: one depth image, a thousand candidate actions.

A plan scores many actions against one image, so most of :meth:`DGQNN.predict`'s work is the
same for every candidate. :class:`CandidateScorer` takes a DGQNN or an ensemble of them
(:mod:`dyngrasp.learn.nets`, weights as they are when it is built) and rearranges, without
changing what it computes:

* the action normalisation and the gesture's one-hot input are folded into the first
  action layer's weights and bias (one bias per gesture), and the first action layers of
  every member are one matrix, so that layer is a single matrix product for the ensemble;
* the head's first layer is split into its image half and its action half; the image half
  plus the bias is computed once per image (:meth:`CandidateScorer.bind`), the candidates
  pay only for the action half;
* the two output logits become one, their difference, through a sigmoid (the softmax's
  success probability);
* the members' image streams run as one: their first convolutions side by side, their
  second as a grouped convolution, one pass of the image for the whole ensemble.

The probabilities equal :meth:`DGQNNEnsemble.predict`'s (:meth:`DGQNN.predict`'s for one
network) up to float32 rounding (``tests/test_planner.py`` checks 1e-5); the ranking of the
planner's candidates by them is what the planner benchmark and the label checks measure.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from torch import nn

from dyngrasp.learn.nets import DGQNN, IMAGE_SHAPE, N_ACTION, N_GESTURES, DGQNNEnsemble


@dataclass(frozen=True)
class BoundImage:
    """What the candidates of one image share: per member, the head's first layer evaluated on
    the image features plus its bias, (n_members, head width)."""

    head_image: torch.Tensor


class CandidateScorer:
    """Success probabilities of many actions on one image, for a DGQNN or a DGQNN ensemble.

    Args:
        net: A :class:`~dyngrasp.learn.nets.DGQNN` or :class:`~dyngrasp.learn.nets.DGQNNEnsemble`
            (put in eval mode; its weights are read now, later changes are not seen).
    """

    def __init__(self, net: DGQNN | DGQNNEnsemble):
        if isinstance(net, DGQNNEnsemble):
            members, kappa = list(net.members), float(net.kappa)
        elif isinstance(net, DGQNN):
            members, kappa = [net], 0.0
        else:
            raise TypeError(f"a CandidateScorer scores a DGQNN or a DGQNNEnsemble, not a {type(net).__name__}")
        net.eval()  # the planner's network, wherever else it is used, scores without dropout
        self.members = members
        self.kappa = kappa
        width = DGQNN.image_width
        with torch.no_grad():
            w1, b1 = [], []
            for m in members:
                lin = m.action[0]
                w = lin.weight.double()  # (width, 7 + gestures)
                std, mean = m.action_std.double(), m.action_mean.double()
                wa = w[:, :N_ACTION] / std  # normalisation folded in: W (a - mean) / std
                w1.append(wa)
                b1.append(lin.bias.double()[None, :] - (wa @ mean)[None, :] + w[:, N_ACTION:].T)  # (gestures, width)
            self.w1 = torch.cat(w1).float().T.contiguous()  # (7, members x width)
            self.b1 = torch.cat(b1, 1).float().contiguous()  # (gestures, members x width)
            self.action_width = members[0].action[0].out_features
            self.w2 = [(m.action[2].weight.detach().clone(), m.action[2].bias.detach().clone()) for m in members]
            self.head_image_w = [(m.head[0].weight[:, :width].detach().clone(), m.head[0].bias.detach().clone())
                                 for m in members]
            self.head_action_w = [m.head[0].weight[:, width:].detach().contiguous().clone() for m in members]
            self.out = [((m.head[3].weight[1] - m.head[3].weight[0]).detach().clone(),
                         float(m.head[3].bias[1] - m.head[3].bias[0])) for m in members]
            c1, c2 = [m.image[0] for m in members], [m.image[3] for m in members]
            self.conv1 = (torch.cat([c.weight for c in c1]).clone(), torch.cat([c.bias for c in c1]).clone(),
                          c1[0].padding)
            self.conv2 = (torch.cat([c.weight for c in c2]).clone(), torch.cat([c.bias for c in c2]).clone(),
                          c2[0].padding)
            self.image_fc = [(m.image[7].weight.detach().clone(), m.image[7].bias.detach().clone()) for m in members]
            self.depth_norm = [(float(m.depth_mean), float(m.depth_std)) for m in members]

    @torch.no_grad()
    def bind(self, depth) -> BoundImage:
        """The image's share of every candidate's score, for one network input image (24, 32) [m]."""
        d = torch.as_tensor(np.asarray(depth, np.float32))
        if tuple(d.shape) != IMAGE_SHAPE:
            raise ValueError(f"bind takes one network input image {IMAGE_SHAPE}, got shape {tuple(d.shape)}")
        n = len(self.members)
        x = torch.cat([((d - mean) / std)[None, None] for mean, std in self.depth_norm], 1)  # (1, members, H, W)
        w, b, pad = self.conv1
        x = nn.functional.max_pool2d(torch.relu(nn.functional.conv2d(x, w, b, padding=pad, groups=n)), 2)
        w, b, pad = self.conv2
        x = nn.functional.max_pool2d(torch.relu(nn.functional.conv2d(x, w, b, padding=pad, groups=n)), 2)
        x = x.reshape(n, -1)  # member i's channels, flattened as its own image stream flattens them
        feats = [torch.relu(nn.functional.linear(x[i], w, b)) for i, (w, b) in enumerate(self.image_fc)]
        return BoundImage(torch.stack([nn.functional.linear(f, w, b) for f, (w, b) in zip(feats, self.head_image_w)]))

    @torch.no_grad()
    def member_probs(self, image: BoundImage, actions, gesture: int) -> np.ndarray:
        """(n_members, N) success probabilities of network actions (N, 7) (float32, as
        :func:`~dyngrasp.learn.nets.action_input` makes them) for the gesture index."""
        a = torch.as_tensor(np.asarray(actions, np.float32))
        if a.dim() != 2 or a.shape[1] != N_ACTION:
            raise ValueError(f"actions must have shape (N, {N_ACTION}), got {tuple(a.shape)}")
        if not 0 <= int(gesture) < N_GESTURES:
            raise ValueError(f"gesture index must be in [0, {N_GESTURES}), got {gesture}")
        if image.head_image.shape[0] != len(self.members):
            raise ValueError("the bound image belongs to another network")
        x = torch.relu(torch.addmm(self.b1[int(gesture)], a, self.w1))  # every member's first layer
        k = self.action_width
        out = []
        for i, ((w2, b2), wh, (wo, bo)) in enumerate(zip(self.w2, self.head_action_w, self.out)):
            h = torch.relu(nn.functional.linear(x[:, i * k:(i + 1) * k], w2, b2))
            h = torch.relu(nn.functional.linear(h, wh, image.head_image[i]))
            out.append(torch.sigmoid(h @ wo + bo))
        return torch.stack(out).numpy()

    def predict(self, image: BoundImage, actions, gesture: int) -> np.ndarray:
        """(N,) the network's score: a member's probability, or the ensemble's lower bound
        ``mean - kappa * std`` over its members (as :meth:`DGQNNEnsemble.predict`)."""
        p = self.member_probs(image, actions, gesture)
        if len(p) == 1:
            return p[0]
        return p.mean(0) - self.kappa * p.std(0)
