"""Binary classification scores, computed from the confusion counts (no warnings, no NaN).

F1, precision and recall are 0 when undefined (no predicted or no true positives), the
convention of scikit-learn's ``zero_division=0``: an affordance that is never predicted scores 0.
"""

from __future__ import annotations

import numpy as np

from affordlearn.learn._path import f1_from_counts  # one F1: LMCACV's folds score with it too

SCORE_NAMES = ("f1", "accuracy", "precision", "recall")


def confusion_counts(y_true: np.ndarray, y_pred: np.ndarray) -> tuple[int, int, int, int]:
    """(true positives, false positives, false negatives, true negatives)."""
    t = np.asarray(y_true).astype(bool)
    p = np.asarray(y_pred).astype(bool)
    if t.shape != p.shape:
        raise ValueError(f"y_true has shape {t.shape} but y_pred {p.shape}")
    tp = int(np.sum(t & p))
    fp = int(np.sum(~t & p))
    fn = int(np.sum(t & ~p))
    tn = int(np.sum(~t & ~p))
    return tp, fp, fn, tn


def f1_score(y_true: np.ndarray, y_pred: np.ndarray) -> float:
    """F1 of the positive class: 2 TP / (2 TP + FP + FN), 0 when that is 0/0."""
    tp, fp, fn, _ = confusion_counts(y_true, y_pred)
    return f1_from_counts(tp, fp, fn)


def binary_scores(y_true: np.ndarray, y_pred: np.ndarray) -> dict[str, float]:
    """F1, accuracy, precision and recall of binary predictions."""
    tp, fp, fn, tn = confusion_counts(y_true, y_pred)
    n = tp + fp + fn + tn
    return {
        "f1": f1_from_counts(tp, fp, fn),
        "accuracy": (tp + tn) / n if n else 0.0,
        "precision": tp / (tp + fp) if (tp + fp) else 0.0,
        "recall": tp / (tp + fn) if (tp + fn) else 0.0,
    }


def roc_auc(y_true: np.ndarray, score: np.ndarray) -> float:
    """Area under the ROC curve of a continuous score: P(score of a positive > score of a negative).

    Ties count one half (the Mann-Whitney U statistic from average ranks), so a constant score
    gives 0.5. NaN when ``y_true`` holds only one class: the area is undefined then.
    """
    t = np.asarray(y_true).astype(bool)
    s = np.asarray(score, dtype=np.float64)
    if t.shape != s.shape:
        raise ValueError(f"y_true has shape {t.shape} but score {s.shape}")
    n_pos, n_neg = int(t.sum()), int((~t).sum())
    if n_pos == 0 or n_neg == 0:
        return float("nan")
    order = np.argsort(s, kind="stable")
    ranks = np.empty(s.size)
    sorted_s = s[order]
    # average rank (1-based) of every run of equal scores
    starts = np.r_[0, np.flatnonzero(np.diff(sorted_s)) + 1]
    stops = np.r_[starts[1:], s.size]
    for a, b in zip(starts, stops):
        ranks[order[a:b]] = 0.5 * (a + b + 1)
    u = ranks[t].sum() - n_pos * (n_pos + 1) / 2.0
    return float(u / (n_pos * n_neg))
