"""Binary classification scores: scikit-learn's, with the package's conventions (no warnings, no NaN).

F1, precision and recall are 0 when undefined (no predicted or no true positives), the
convention of scikit-learn's ``zero_division=0``: an affordance that is never predicted scores 0.
"""

from __future__ import annotations

import numpy as np

from affordlearn.learn._path import f1_from_counts  # LMCACV's folds' F1


SCORE_NAMES = ("f1", "accuracy", "precision", "recall")


def f1_score(y_true: np.ndarray, y_pred: np.ndarray) -> float:
    """F1 of the positive class: 2 TP / (2 TP + FP + FN), 0 when that is 0/0.

    From the counts, as LMCACV's folds score: the baselines' CV calls it about 180 000 times a run
    (every fold, PCA dimension and split), where scikit-learn's input checks cost 1 ms a call; it
    equals ``precision_recall_fscore_support``'s F1 (tests/evaluation/test_metrics_baselines.py).
    """
    t = np.asarray(y_true).astype(bool)
    p = np.asarray(y_pred).astype(bool)
    if t.shape != p.shape:
        raise ValueError(f"y_true has shape {t.shape} but y_pred {p.shape}")
    return f1_from_counts(int(np.sum(t & p)), int(np.sum(~t & p)), int(np.sum(t & ~p)))


def binary_scores(y_true: np.ndarray, y_pred: np.ndarray) -> dict[str, float]:
    """F1, accuracy, precision and recall of binary predictions (scikit-learn's, ``zero_division=0``)."""
    from sklearn.metrics import precision_recall_fscore_support

    t = np.asarray(y_true).astype(bool)
    p = np.asarray(y_pred).astype(bool)
    if t.shape != p.shape:
        raise ValueError(f"y_true has shape {t.shape} but y_pred {p.shape}")
    if not t.size:
        return {"f1": 0.0, "accuracy": 0.0, "precision": 0.0, "recall": 0.0}
    precision, recall, f1, _ = precision_recall_fscore_support(t, p, labels=[True], average=None, zero_division=0)
    return {"f1": float(f1[0]), "accuracy": float(np.mean(t == p)), "precision": float(precision[0]),
            "recall": float(recall[0])}


def roc_auc(y_true: np.ndarray, score: np.ndarray) -> float:
    """Area under the ROC curve of a continuous score (scikit-learn's ``roc_auc_score``): P(score of a
    positive > score of a negative), ties counting one half, so a constant score gives 0.5. NaN when
    ``y_true`` holds only one class: the area is undefined then."""
    from sklearn.metrics import roc_auc_score

    t = np.asarray(y_true).astype(bool)
    s = np.asarray(score, dtype=np.float64)
    if t.shape != s.shape:
        raise ValueError(f"y_true has shape {t.shape} but score {s.shape}")
    if t.all() or not t.any():
        return float("nan")
    return float(roc_auc_score(t, s))
