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
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import torch
from torch import nn

from . import nets, perception
from .progress import bar as progress_bar
from .gestures import GESTURES

CHECKPOINT_VERSION = 2  # 2: the input view is saved with the weights; ensembles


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


def schedule_from_params(params: dict, key: str) -> TrainConfig:
    """The TrainConfig of ``params["train"][key]``; a bad value raises ValueError naming the key."""
    try:
        t = params["train"][key]
        return TrainConfig(lr=float(t["lr"]), batch_size=int(t["batch_size"]), epochs=int(t["epochs"]),
                           momentum=float(t["momentum"]), dropout=float(t["dropout"]),
                           seed=int(params["train"]["seed"]), threads=int(params["train"]["threads"]),
                           view_cell_m=float(t.get("view_cell_m", 0.0)),
                           class_weight=str(t.get("class_weight", "none")), members=int(t.get("members", 1)),
                           kappa=float(t.get("kappa", 1.0)), flip_augment=bool(t.get("flip_augment", False)))
    except (KeyError, TypeError, ValueError) as exc:
        raise ValueError(f"params: train.{key}: {exc}") from exc


GSNN_TABLE2 = TrainConfig(lr=0.01, batch_size=64, epochs=30, momentum=0.5, dropout=0.5)
DGQNN_TABLE2 = TrainConfig(lr=0.0001, batch_size=100, epochs=100, momentum=0.9, dropout=0.5)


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


def set_determinism(seed: int, threads: int) -> torch.Generator:
    torch.manual_seed(seed)
    torch.set_num_threads(threads)
    torch.use_deterministic_algorithms(True)
    return torch.Generator().manual_seed(seed)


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

def roc_auc(scores: np.ndarray, labels: np.ndarray) -> float:
    """Area under the ROC curve (Mann-Whitney U with tied ranks averaged)."""
    s, y = np.asarray(scores, float), np.asarray(labels, bool)
    n1, n0 = int(y.sum()), int((~y).sum())
    if n1 == 0 or n0 == 0:
        return float("nan")
    order = np.argsort(s, kind="mergesort")
    ranks = np.empty(len(s))
    sorted_s = s[order]
    i = 0
    while i < len(s):
        j = i
        while j + 1 < len(s) and sorted_s[j + 1] == sorted_s[i]:
            j += 1
        ranks[order[i:j + 1]] = (i + j) / 2 + 1
        i = j + 1
    return float((ranks[y].sum() - n1 * (n1 + 1) / 2) / (n1 * n0))


def average_precision(scores: np.ndarray, labels: np.ndarray) -> float:
    """Average precision: the mean of the precision at each positive, ranked by score."""
    s, y = np.asarray(scores, float), np.asarray(labels, bool)
    if y.sum() == 0:
        return float("nan")
    order = np.argsort(-s, kind="mergesort")
    hits = y[order]
    precision = np.cumsum(hits) / np.arange(1, len(hits) + 1)
    return float(precision[hits].mean())


def calibration(probs: np.ndarray, labels: np.ndarray, bins: int = 10) -> pd.DataFrame:
    """Reliability table: per probability bin, mean predicted vs observed success rate."""
    p, y = np.asarray(probs, float), np.asarray(labels, float)
    edges = np.linspace(0, 1, bins + 1)
    idx = np.clip(np.digitize(p, edges) - 1, 0, bins - 1)
    rows = []
    for b in range(bins):
        m = idx == b
        rows.append({"bin_lo": edges[b], "bin_hi": edges[b + 1], "n": int(m.sum()),
                     "mean_predicted": float(p[m].mean()) if m.any() else np.nan,
                     "observed": float(y[m].mean()) if m.any() else np.nan})
    return pd.DataFrame(rows)


def binary_metrics(probs: np.ndarray, labels: np.ndarray, threshold: float = 0.5) -> dict:
    p, y = np.asarray(probs, float), np.asarray(labels, bool)
    pred = p >= threshold
    tp, fp, fn = int((pred & y).sum()), int((pred & ~y).sum()), int((~pred & y).sum())
    return {"test_accuracy": float((pred == y).mean()), "precision": tp / (tp + fp) if tp + fp else float("nan"),
            "recall": tp / (tp + fn) if tp + fn else float("nan"), "roc_auc": roc_auc(p, y),
            "average_precision": average_precision(p, y), "positive_rate": float(y.mean()),
            "n_test": int(len(y))}


def confusion(pred: np.ndarray, truth: np.ndarray, n: int = len(GESTURES)) -> np.ndarray:
    m = np.zeros((n, n), int)
    for t, p in zip(truth, pred):
        m[int(t), int(p)] += 1
    return m


# --------------------------------------------------------------------------- checkpoints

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
    tmp = path.with_suffix(path.suffix + ".tmp")
    torch.save(payload, tmp)
    tmp.replace(path)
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


# --------------------------------------------------------------------------- dataset -> arrays

GRASP_ACTION_COLUMNS = ("x", "y", "z", "psi", "theta", "phi", "dphi", "q")
"""The dataset columns :func:`grasp_arrays` reads besides the image, gesture and success."""


def gesture_arrays(df: pd.DataFrame, view_cell_m: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """(images (N, 24, 32) float32, gesture class (N,) int64) from a gesture dataset frame;
    ``view_cell_m`` picks the image (:func:`dyngrasp.dataset.network_images`)."""
    from .dataset import network_images

    cls = df["gesture"].map({g: i for i, g in enumerate(GESTURES)})
    if cls.isna().any():
        raise ValueError(f"unknown gesture labels: {sorted(set(df['gesture'][cls.isna()]))}")
    return network_images(df, view_cell_m), cls.to_numpy(np.int64)


def grasp_arrays(df: pd.DataFrame, view_cell_m: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(images, actions (N, 7) float32, gesture class (N,), success (N,) int64) from grasp rows.

    Actions are the networks' (:func:`dyngrasp.nets.action_input`): yaw relative to phi0 and,
    with a canonical view, (x, y) in the canonical frame. The phi0 an action was sampled about
    is ``phi - dphi`` (0 where perception failed)."""
    images, g = gesture_arrays(df, view_cell_m)
    absolute = df[["x", "y", "z", "psi", "theta", "phi", "q"]].to_numpy(np.float64)
    phi0 = (df["phi"] - df["dphi"]).to_numpy(np.float64)
    actions = nets.action_input(absolute, phi0, canonical=bool(view_cell_m))
    return images, actions, g, df["success"].to_numpy(np.int64)
