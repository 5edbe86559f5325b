"""Training the GSNN and the DGQNN: splits by object, SGD with momentum, metrics, checkpoints.

Cross-entropy target of the DGQNN: the episode's **success** (lifted and x < 1 cm^2) as a
binary class, the network outputting two logits. Q is a deterministic function of x with
the success threshold at Q = -0.26; most of Q's range below it is "never lifted" (Q = -1),
so regressing Q would spend the network on the failure modes, while the planner only needs
to rank actions by their chance of holding. The class probability is that ranking, and its
calibration is checked in the notebook.
"""
from __future__ import annotations

import time
from dataclasses import asdict

import numpy as np
import pandas as pd
import torch
from torch import nn

from dyngrasp.learn import inputs as net_inputs
from dyngrasp.learn import nets
from dyngrasp.infra.progress import bar as progress_bar
from dyngrasp.learn.scores import average_precision
from dyngrasp.learn.checkpoints import new_model
from dyngrasp.learn.scores import roc_auc
from dyngrasp.learn.schedule import TrainConfig
from dyngrasp.learn.schedule import set_determinism


def split_by_object(object_ids, fractions=(0.8, 0.1, 0.1), seed: int = 0) -> dict[str, np.ndarray]:
    """Row indices of train / val / test, splitting by object instance (rows of one object
    are strongly correlated, so they never straddle two splits)."""
    f = np.asarray(fractions, float)
    if f.shape != (3,) or np.any(f < 0) or not np.isclose(f.sum(), 1.0):
        raise ValueError(f"split fractions must be three non-negative numbers summing to 1, got {fractions}")
    ids = np.asarray(object_ids)
    uniq = np.unique(ids)
    perm = np.random.default_rng(seed).permutation(uniq)
    n_train = int(round(f[0] * len(uniq)))
    n_val = int(round(f[1] * len(uniq)))
    groups = {"train": perm[:n_train], "val": perm[n_train:n_train + n_val], "test": perm[n_train + n_val:]}
    return {k: np.flatnonzero(np.isin(ids, v)) for k, v in groups.items()}


def train(model: nn.Module, inputs: dict[str, tuple], targets: dict[str, np.ndarray], cfg: TrainConfig,
          progress: bool = True, desc: str | None = None) -> pd.DataFrame:
    """Train ``model`` with SGD + momentum and cross-entropy; returns the per-epoch history.

    ``inputs[split]`` is the tuple of arrays the model's ``forward`` takes; ``targets[split]``
    the integer classes. Data are held in memory as tensors and batched by index.
    """
    gen = set_determinism(cfg.seed, cfg.threads)
    X = {k: tuple(torch.as_tensor(np.asarray(a)) for a in v) for k, v in inputs.items()}
    Y = {k: torch.as_tensor(np.asarray(v, np.int64)) for k, v in targets.items()}
    opt = torch.optim.SGD(model.parameters(), lr=cfg.lr, momentum=cfg.momentum)
    loss_fn = nn.CrossEntropyLoss(weight=class_weights(Y["train"], cfg, model.n_classes))
    n = len(Y["train"])
    hist = []
    t_train = 0.0
    bar = progress_bar(range(cfg.epochs), desc=desc or f"training {type(model).__name__}", unit="epoch",
                       progress=progress)
    for epoch in bar:
        model.train()
        t0 = time.perf_counter()
        perm = torch.randperm(n, generator=gen)
        total = 0.0
        for b in range(0, n, cfg.batch_size):
            idx = perm[b:b + cfg.batch_size]
            opt.zero_grad(set_to_none=True)
            batch = [x[idx] for x in X["train"]]
            if cfg.flip_augment:
                batch[0] = random_flips(batch[0], gen)
            loss = loss_fn(model(*batch), Y["train"][idx])
            loss.backward()
            opt.step()
            total += float(loss.detach()) * len(idx)
        t_train += time.perf_counter() - t0
        row = {"epoch": epoch + 1, "train_loss": total / n, "train_time_s": t_train}
        for split in ("val",):
            if split in X and len(Y[split]):
                loss, acc = evaluate_loss(model, X[split], Y[split])
                row[f"{split}_loss"], row[f"{split}_accuracy"] = loss, acc
        hist.append(row)
        bar.set_postfix(train_loss=f"{row['train_loss']:.4f}", val_loss=f"{row.get('val_loss', float('nan')):.4f}",
                        samples_per_s=f"{n * (epoch + 1) / max(t_train, 1e-9):,.0f}")
    bar.close()
    return pd.DataFrame(hist)


def random_flips(images: torch.Tensor, gen: torch.Generator) -> torch.Tensor:
    """Each image (N, H, W) flipped left-right and/or up-down with probability 1/2 each.

    Label-preserving for the gesture, which depends on the object's extents only: the
    canonical view of an object turned by pi or mirrored has the same extents. (Not for the
    DGQNN, whose action is given in the image's frame.)"""
    lr = torch.rand(len(images), generator=gen) < 0.5
    ud = torch.rand(len(images), generator=gen) < 0.5
    out = torch.where(lr[:, None, None], images.flip(-1), images)
    return torch.where(ud[:, None, None], out.flip(-2), out)


def class_weights(y, cfg: TrainConfig, n_classes: int = 2) -> torch.Tensor | None:
    """Cross-entropy class weights: None, or for ``balanced`` n / (K n_c) over the K classes
    present (the rare successes weigh as much in total as the failures; an absent class gets 0)."""
    if cfg.class_weight == "none":
        return None
    y = torch.as_tensor(np.asarray(y, np.int64))
    counts = torch.bincount(y, minlength=n_classes).double()
    w = torch.where(counts > 0, len(y) / (int((counts > 0).sum()) * counts.clamp(min=1)), torch.zeros_like(counts))
    return w.float()


def train_dgqnn(inputs: dict[str, tuple], targets: dict[str, np.ndarray], cfg: TrainConfig,
                progress: bool = True, desc: str = "DGQNN") -> tuple[nn.Module, pd.DataFrame]:
    """A DGQNN (``cfg.members == 1``) or an ensemble of them, normalised on and trained on the
    training split; member m is initialised and batched from ``cfg.seed + m``. Returns the
    model and the history (one row per member and epoch; ``member`` column)."""
    tr = inputs["train"]
    members, hists = [], []
    for m in range(cfg.members):
        mcfg = TrainConfig(**{**asdict(cfg), "seed": cfg.seed + m, "members": 1})
        net = new_model("DGQNN", mcfg)
        net.set_normalisation(tr[0], tr[1])
        h = train(net, inputs, targets, mcfg, progress=progress,
                  desc=desc if cfg.members == 1 else f"{desc} member {m + 1}/{cfg.members}")
        members.append(net)
        hists.append(h.assign(member=m))
    if cfg.members == 1:
        return members[0], hists[0]
    ens = nets.DGQNNEnsemble(cfg.members, cfg.dropout, cfg.view_cell_m, cfg.kappa)
    for dst, src in zip(ens.members, members):
        dst.load_state_dict(src.state_dict())
    return ens.eval(), pd.concat(hists, ignore_index=True)


def fit_gsnn(cfg: TrainConfig, images: np.ndarray, labels: np.ndarray, splits: dict[str, np.ndarray],
             ) -> tuple[nn.Module, pd.DataFrame, float, np.ndarray]:
    """A GSNN trained on the training split of ``images`` / ``labels`` (the gesture dataset's
    network images and gesture indices; ``splits``: row indices per split, :func:`split_by_object`),
    normalised on the training images. Returns the model, its history, the training wall time
    [s] and its predicted gesture index for every test image."""
    model = new_model("GSNN", cfg)
    model.set_normalisation(images[splits["train"]])
    split_inputs = {k: (images[v],) for k, v in splits.items()}
    targets = {k: labels[v] for k, v in splits.items()}
    t0 = time.perf_counter()
    hist = train(model, split_inputs, targets, cfg)
    wall = time.perf_counter() - t0
    pred = model.predict(images[splits["test"]]).argmax(1)
    return model, hist, wall, pred


class GraspData:
    """The grasp dataset's rows ``df`` by object split (``splits``: row indices per split,
    :func:`split_by_object`), as the DGQNN's inputs for any input view: the arrays of
    :func:`dyngrasp.learn.inputs.grasp_arrays` are computed once per ``view_cell_m``."""

    def __init__(self, df: pd.DataFrame, splits: dict[str, np.ndarray]):
        self.df, self.splits = df, splits
        self._arrays: dict[float, tuple] = {}

    def arrays(self, view: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(images, actions, gesture, success) of every row for the input ``view`` (``view_cell_m``)."""
        if view not in self._arrays:
            self._arrays[view] = net_inputs.grasp_arrays(self.df, view)
        return self._arrays[view]

    def split_inputs(self, view: float, extra: tuple | None = None) -> tuple[dict[str, tuple], dict[str, np.ndarray]]:
        """Inputs and targets per split; ``extra`` (the arrays of other rows, such as the on-policy
        rounds') joins the training split only."""
        a = self.arrays(view)
        split_inputs = {k: tuple(x[v] for x in a[:3]) for k, v in self.splits.items()}
        targets = {k: a[3][v] for k, v in self.splits.items()}
        if extra is not None:
            split_inputs["train"] = tuple(np.concatenate([x, e]) for x, e in zip(split_inputs["train"], extra[:3]))
            targets["train"] = np.concatenate([targets["train"], extra[3]])
        return split_inputs, targets

    def scores(self, model: nn.Module, view: float, split: str) -> np.ndarray:
        """``model``'s predicted success probability of every row of ``split``."""
        return model.predict(*self.split_inputs(view)[0][split])

    def lever_row(self, model: nn.Module, view: float, wall: float) -> dict:
        """ROC AUC and average precision of ``model`` on the validation and test splits, and its
        training time ``wall`` [s] (``train s``): one row of the notebook's lever table."""
        out = {}
        for split in ("val", "test"):
            p, y = self.scores(model, view, split), self.arrays(view)[3][self.splits[split]]
            out[f"{split} ROC AUC"] = roc_auc(p, y)
            out[f"{split} AP"] = average_precision(p, y)
        out["train s"] = wall
        return out


def learning_curve(arch: str, inputs: dict[str, tuple], targets: dict[str, np.ndarray], groups, cfg: TrainConfig,
                   fractions=(0.25, 0.5, 1.0), seed: int = 0, progress: bool = True) -> pd.DataFrame:
    """Test ROC AUC and average precision of ``arch`` trained on growing subsets of the training split.

    The subsets are nested and drawn by object (``groups``: the object id of every training
    row), so a fraction f trains on the rows of the first f of the training objects in a seeded
    random order. Each model is initialised from ``cfg.seed`` and normalised on its own subset;
    validation and test splits are the full ones. Answers "would more data help?".
    """
    groups = np.asarray(groups)
    if len(groups) != len(targets["train"]):
        raise ValueError("learning_curve needs one group (object id) per training row")
    fr = [float(f) for f in fractions]
    if not fr or any(not 0 < f <= 1 for f in fr):
        raise ValueError(f"learning-curve fractions must be in (0, 1], got {fractions!r}")
    objs = np.random.default_rng(seed).permutation(np.unique(groups))
    rows = []
    for f in sorted(fr):
        keep = np.isin(groups, objs[:max(1, int(round(f * len(objs))))])
        sub = {**inputs, "train": tuple(np.asarray(a)[keep] for a in inputs["train"])}
        sub_y = {**targets, "train": np.asarray(targets["train"])[keep]}
        model = new_model(arch, cfg)
        if hasattr(model, "set_normalisation"):
            a = sub["train"]
            model.set_normalisation(a[0], a[1] if len(a) > 2 else None)
        t0 = time.perf_counter()
        train(model, sub, sub_y, cfg, progress=progress, desc=f"learning curve {f:.0%}")
        probs = torch.softmax(logits(model, tuple(torch.as_tensor(np.asarray(x)) for x in inputs["test"])), 1)[:, 1]
        y = np.asarray(targets["test"])
        p = probs.numpy()
        rows.append({"fraction": f, "n_train": int(keep.sum()), "n_train_success": int(sub_y["train"].sum()),
                     "roc_auc": roc_auc(p, y), "average_precision": average_precision(p, y),
                     "wall_s": time.perf_counter() - t0})
    return pd.DataFrame(rows)


@torch.no_grad()
def logits(model: nn.Module, X: tuple, batch: int = 4096) -> torch.Tensor:
    model.eval()
    n = len(X[0])
    return torch.cat([model(*(x[b:b + batch] for x in X)) for b in range(0, n, batch)]) if n else torch.zeros(0, 2)


def evaluate_loss(model, X, Y) -> tuple[float, float]:
    out = logits(model, X)
    return float(nn.functional.cross_entropy(out, Y)), float((out.argmax(1) == Y).float().mean())


# --------------------------------------------------------------------------- metrics


# --------------------------------------------------------------------------- checkpoints


# --------------------------------------------------------------------------- dataset -> arrays

"""The dataset columns :func:`grasp_arrays` reads besides the image, gesture and success."""


