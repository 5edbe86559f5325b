"""Scores of a classifier: ROC AUC, average precision, calibration, binary metrics, confusion matrix."""
from __future__ import annotations

import numpy as np
import pandas as pd
from dyngrasp.sim.gestures import GESTURES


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
