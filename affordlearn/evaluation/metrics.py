"""Binary classification scores with scikit-learn's conventions (no warnings, no NaN).

F1, precision and recall are 0 when undefined (no predicted or no true positives), the
convention of scikit-learn's ``zero_division=0``: an affordance that is never predicted scores 0.
They are computed from the confusion counts, each one division of integers as scikit-learn
divides them, so they equal ``precision_recall_fscore_support``'s to the bit
(tests/evaluation/test_metrics_baselines.py), without its input checks (1-3 ms a call; a run
scores ~10 000 splits and ~180 000 CV folds). ROC AUC is scikit-learn's (:func:`roc_auc`).
"""

from __future__ import annotations

import numpy as np


SCORE_NAMES = ("f1", "accuracy", "precision", "recall")


def _counts(y_true: np.ndarray, y_pred: np.ndarray) -> tuple[np.ndarray, np.ndarray, int, int, int]:
    """(truth, prediction, TP, FP, FN) of two equal-shaped label arrays."""
    t = np.asarray(y_true).astype(bool)
    p = np.asarray(y_pred).astype(bool)
    if t.shape != p.shape:
        raise ValueError(f"y_true has shape {t.shape} but y_pred {p.shape}")
    return t, p, int(np.sum(t & p)), int(np.sum(~t & p)), int(np.sum(t & ~p))


def f1_score(y_true: np.ndarray, y_pred: np.ndarray) -> float:
    """F1 of the positive class: 2 TP / (2 TP + FP + FN), 0 when that is 0/0 (LMCACV's folds' F1)."""
    from affordlearn.learn._path import f1_from_counts  # here: importing learn/ loads numba

    return f1_from_counts(*_counts(y_true, y_pred)[2:])


def binary_scores(y_true: np.ndarray, y_pred: np.ndarray) -> dict[str, float]:
    """F1, accuracy, precision and recall of binary predictions (scikit-learn's, ``zero_division=0``)."""
    from affordlearn.learn._path import f1_from_counts  # the one F1 (see f1_score)

    t, p, tp, fp, fn = _counts(y_true, y_pred)
    if not t.size:
        return {"f1": 0.0, "accuracy": 0.0, "precision": 0.0, "recall": 0.0}
    return {"f1": f1_from_counts(tp, fp, fn), "accuracy": float(np.mean(t == p)),
            "precision": tp / (tp + fp) if tp else 0.0, "recall": tp / (tp + fn) if tp else 0.0}


def roc_auc(y_true: np.ndarray, score: np.ndarray) -> float:
    """Area under the ROC curve of a continuous score (scikit-learn's): P(score of a positive > score
    of a negative), ties counting one half, so a constant score gives 0.5. NaN when ``y_true`` holds
    only one class: the area is undefined then.

    ``roc_auc_score``'s own computation (``auc`` of ``roc_curve``), equal to it to the bit, called
    without scikit-learn's parameter validation, which costs half of each call (a transfer scores
    ~4 000 AUCs). The exact pair count differs from it in the last place, which at %.6g changes an
    AUC whose 7th digit is a final 5 (AUCs are k / (P N): cornell-rgbd's transfer_splits.csv has nine).
    """
    from sklearn import config_context
    from sklearn.metrics import auc, roc_curve

    t = np.asarray(y_true).astype(bool)
    s = np.asarray(score, dtype=np.float64)
    if t.shape != s.shape:
        raise ValueError(f"y_true has shape {t.shape} but score {s.shape}")
    if t.all() or not t.any():
        return float("nan")
    with config_context(skip_parameter_validation=True):
        fpr, tpr, _ = roc_curve(t, s)
        return float(auc(fpr, tpr))
