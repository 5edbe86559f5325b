"""A calibration map for the DGQNN's score: Platt scaling fitted on a held-out split.

The planner ranks candidates by the DGQNN's score (for the ensemble the lower confidence bound
``mean - kappa * std`` of the members' probabilities, which is not a probability itself), and the
class-balanced loss trains the networks to over-predict success. Neither matters for the ranking,
but a reader wants the score to mean a success probability. Platt scaling (Platt 1999,
"Probabilistic outputs for support vector machines"; for neural networks Niculescu-Mizil &
Caruana 2005, "Predicting good probabilities with supervised learning") fits
``p = sigmoid(a * s + b)`` to the labels of a held-out split by maximum likelihood. With ``a > 0``
the map is strictly increasing, so the planner's first choice and every ranking are unchanged;
only what the score claims changes (the planner ranks by the raw score).

The map is fitted on uniformly sampled grasps. The grasp the planner executes is the best-scored
of many candidates, so its score is selected for being high and the map does not make it that
grasp's success probability: it calibrates the score of a typical candidate.

The calibration error is read from the reliability table of :func:`dyngrasp.learn.scores.calibration`
(the same bins as the reliability diagram).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dyngrasp.learn.scores import calibration as reliability_table

MAX_NEWTON_STEPS = 100


def _sigmoid(z: np.ndarray) -> np.ndarray:
    return 0.5 * (1.0 + np.tanh(0.5 * z))  # the logistic function without overflow


@dataclass(frozen=True)
class Platt:
    """``p = sigmoid(a * score + b)``; ``n_fit``: the scores it was fitted on."""

    a: float
    b: float
    n_fit: int

    @classmethod
    def fit(cls, scores, labels, steps: int = MAX_NEWTON_STEPS) -> "Platt":
        """Maximum-likelihood fit on ``scores`` and boolean ``labels`` by Newton's method, with
        Platt's smoothed targets ``(n+ + 1) / (n+ + 2)`` and ``1 / (n- + 2)`` (no infinite slope when
        the scores separate the classes), constrained to ``a >= 0``: where the unconstrained slope
        is not positive (scores that do not rise with success, e.g. an untrained network) the
        likelihood's maximum on ``a >= 0`` is ``a = 0``, the constant map to the smoothed base rate.
        The same constant map is the fit when the scores do not vary or the labels hold one class
        only (a tiny validation split): Platt's targets are then one number (with no scores at all
        his prior, 1/2). Raises ``ValueError`` for non-finite scores or a label count that differs."""
        s, y = np.asarray(scores, float).ravel(), np.asarray(labels, bool).ravel()
        if s.shape != y.shape:
            raise ValueError(f"{s.size} scores but {y.size} labels")
        if not np.isfinite(s).all():
            raise ValueError("Platt scaling needs finite scores")
        if s.size == 0:
            return cls.constant(0.5, 0)
        n_pos = int(y.sum())
        n_neg = int(y.size - n_pos)
        t = np.where(y, (n_pos + 1.0) / (n_pos + 2.0), 1.0 / (n_neg + 2.0))
        if n_pos == 0 or n_neg == 0 or s.size < 2 or np.ptp(s) == 0:
            return cls.constant(float(t.mean()), int(s.size))
        X = np.column_stack([s, np.ones_like(s)])
        w = np.zeros(2)
        for _ in range(steps):
            p = _sigmoid(X @ w)
            grad = X.T @ (p - t)
            hess = (X * (p * (1.0 - p))[:, None]).T @ X + 1e-12 * np.eye(2)
            step = np.linalg.solve(hess, grad)
            w = w - step
            if np.abs(step).max() < 1e-10:
                break
        a, b = float(w[0]), float(w[1])
        if not a > 0:  # the concave likelihood's maximum on a >= 0 lies on its boundary
            return cls.constant(float(t.mean()), int(s.size))
        return cls(a, b, int(s.size))

    @classmethod
    def constant(cls, rate: float, n_fit: int) -> "Platt":
        """The map of every score to ``rate`` (``a = 0``)."""
        return cls(0.0, float(np.log(rate / (1.0 - rate))), n_fit)

    def __call__(self, scores) -> np.ndarray:
        return _sigmoid(self.a * np.asarray(scores, float) + self.b)

    def to_dict(self) -> dict:
        return {"method": "platt", "a": round(self.a, 6), "b": round(self.b, 6), "n_fit": self.n_fit,
                "constant": self.a == 0.0}


def expected_calibration_error(probs, labels, bins: int = 10) -> float:
    """Expected calibration error: over the equal-width probability bins of the reliability table
    (:func:`dyngrasp.learn.scores.calibration`, scores outside [0, 1] in its end bins), the mean of
    ``|observed rate - mean predicted|`` weighted by the bin's share of the scores; NaN without scores."""
    p = np.asarray(probs, float).ravel()
    if not p.size:
        return float("nan")
    t = reliability_table(p, labels, bins)
    t = t[t["n"] > 0]
    return float((t["n"] / p.size * (t["observed"] - t["mean_predicted"]).abs()).sum())


def brier_score(probs, labels) -> float:
    """Mean squared difference of the predicted probability and the 0/1 outcome; NaN without scores."""
    p, y = np.asarray(probs, float).ravel(), np.asarray(labels, float).ravel()
    return float(np.mean((p - y) ** 2)) if p.size else float("nan")


def summary(platt: Platt, raw_test, labels_test, fit_split: str, threshold: float = 0.5) -> dict:
    """The raw and the calibrated scores on the test split: ECE, Brier score and the accuracy at
    ``threshold`` against always predicting the test split's majority class (``fit_split``: the
    split the map was fitted on, recorded beside it)."""
    y = np.asarray(labels_test, bool)
    raw = np.asarray(raw_test, float)
    cal = platt(raw)
    clipped = np.clip(raw, 0.0, 1.0)

    def accuracy(p):
        return round(float(((p >= threshold) == y).mean()), 6) if y.size else float("nan")
    return platt.to_dict() | {
        "fit_split": fit_split, "n_test": int(y.size),
        "test_ece_raw": round(expected_calibration_error(clipped, y), 6),
        "test_ece_calibrated": round(expected_calibration_error(cal, y), 6),
        "test_brier_raw": round(brier_score(clipped, y), 6),
        "test_brier_calibrated": round(brier_score(cal, y), 6),
        "test_accuracy_raw": accuracy(raw),
        "test_accuracy_calibrated": accuracy(cal),
        "test_majority_accuracy": round(float(max(y.mean(), 1 - y.mean())), 6) if y.size else float("nan"),
        "threshold": threshold,
    }
