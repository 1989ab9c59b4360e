"""One (affordance, split) job of the paper's protocol: LMCA-R, the d ablation, the votes of a learnt space.

Each function takes the whole dataset plus one split's training mask and CV fold ids and returns
plain numbers and arrays, so the stages can run the jobs in parallel and write whatever they
need. The scaler is always fitted on the training split only ("we standardize all data").
"""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from affordlearn.evaluation.metrics import binary_scores
from affordlearn.evaluation.splits import folds_to_indices


def frac_nonzero_columns(L: np.ndarray) -> float:
    """Fraction of the columns (input features) of L with a non-zero norm: the features kept."""
    L = np.asarray(L)
    return float(np.mean(np.linalg.norm(L, axis=0) > 0.0)) if L.size else 0.0


def standardise_split(X: np.ndarray, train_mask: np.ndarray) -> tuple[np.ndarray, np.ndarray, Any]:
    """(standardised training rows, standardised test rows, the scaler fitted on training rows)."""
    from sklearn.preprocessing import StandardScaler  # here: config_check imports this module

    scaler = StandardScaler().fit(X[train_mask])
    return scaler.transform(X[train_mask]), scaler.transform(X[~train_mask]), scaler


#: The ``lmca`` config keys: LMCACV's parameters the pipeline exposes (the CV folds and the
#: seed are the stage's). Their defaults are LMCACV's own (stages/train.py builds the config
#: group from them), so the class and the config cannot disagree.
LMCA_CONFIG_KEYS = ("n_components", "n_neighbors", "cs", "lams", "n_lams", "eps", "selection", "max_iter",
                    "cv_max_iter", "tol")


def _lmca_kwargs(model: Mapping[str, Any]) -> dict[str, Any]:
    """The keys the refit :class:`~affordlearn.learn.LMCAClassifier` shares with LMCACV."""
    return {
        "n_components": int(model["n_components"]),
        "n_neighbors": int(model["n_neighbors"]),
        "max_iter": int(model["max_iter"]),
        "tol": float(model["tol"]),
    }


def lmca_cv_kwargs(model: Mapping[str, Any]) -> dict[str, Any]:
    """LMCACV's keyword arguments from the ``lmca`` config (keys it lacks keep the class default)."""
    kwargs = {key: model[key] for key in LMCA_CONFIG_KEYS if key in model}
    for key in ("cs", "lams"):
        if kwargs.get(key) is not None:
            kwargs[key] = [float(v) for v in kwargs[key]]
    return kwargs


def train_lmca_split(
    X: np.ndarray,
    y: np.ndarray,
    train_mask: np.ndarray,
    fold: np.ndarray,
    model: Mapping[str, Any],
    seed: int,
) -> dict[str, Any]:
    """Cross-validate c and lambda of LMCA-R on the training split, refit, score the test split.

    Parameters
    ----------
    X : ndarray (N, D), raw features; y : ndarray (N,) binary labels
    train_mask : ndarray of bool (N,)
    fold : ndarray of int (N,), CV fold of every training sample (ignored for test samples)
    model : the ``lmca`` config (:data:`LMCA_CONFIG_KEYS`)
    seed : int, the estimator's random_state

    Returns
    -------
    dict with L (d, D), c, lam, cv_f1 (best mean CV F1), cv_scores (len(cs), n_lams),
    lam_grid (len(cs), n_lams: the penalties tried per c), lam_max (len(cs): NaN for a given
    ``lams``), scaler_mean, scaler_scale (D,), y_pred (test samples, in index order), scores
    (f1, accuracy, precision, recall) and frac_nonzero.
    """
    from affordlearn.learn import LMCACV

    train_mask = np.asarray(train_mask, dtype=bool)
    Xs_train, Xs_test, scaler = standardise_split(X, train_mask)
    y_train = np.asarray(y, dtype=bool)[train_mask]
    y_test = np.asarray(y, dtype=bool)[~train_mask]
    search = LMCACV(cv=folds_to_indices(np.asarray(fold)[train_mask]), random_state=int(seed),
                    **lmca_cv_kwargs(model))
    search.fit(Xs_train, y_train.astype(int))
    y_pred = np.asarray(search.predict(Xs_test)).astype(bool)
    L = np.asarray(search.components_, dtype=float)
    return {
        "L": L,
        "c": float(search.best_c_),
        "lam": float(search.best_lam_),
        "cv_f1": float(search.best_score_),
        "cv_scores": np.asarray(search.cv_results_["mean_test_score"]).reshape(search.lams_.shape),
        "lam_grid": np.asarray(search.lams_, dtype=float),
        "lam_max": np.asarray(search.lam_max_, dtype=float),
        "scaler_mean": scaler.mean_.astype(float),
        "scaler_scale": scaler.scale_.astype(float),
        "y_pred": y_pred,
        "scores": binary_scores(y_test, y_pred),
        "frac_nonzero": frac_nonzero_columns(L),
    }


def lmca_fixed_params(
    X: np.ndarray,
    y: np.ndarray,
    train_mask: np.ndarray,
    model: Mapping[str, Any],
    c: float,
    lam: float,
    n_components: int,
    seed: int,
) -> dict[str, float]:
    """Refit LMCA-R with a split's chosen c and lambda at another projection dimension; test scores.

    The fit is :class:`~affordlearn.learn.LMCACV`'s refit with only ``n_components`` changed
    (a fresh :class:`~affordlearn.learn.LMCAClassifier` at the chosen pair), so at the trained
    dimension it reproduces the train stage's map.
    """
    from affordlearn.learn import LMCAClassifier

    train_mask = np.asarray(train_mask, dtype=bool)
    Xs_train, Xs_test, _ = standardise_split(X, train_mask)
    y = np.asarray(y, dtype=bool)
    kwargs = _lmca_kwargs(model)
    kwargs["n_components"] = int(n_components)
    clf = LMCAClassifier(c=float(c), lam=float(lam), random_state=int(seed), **kwargs)
    clf.fit(Xs_train, y[train_mask].astype(int))
    y_pred = np.asarray(clf.predict(Xs_test)).astype(bool)
    scores = binary_scores(y[~train_mask], y_pred)
    scores["frac_nonzero"] = frac_nonzero_columns(clf.components_)
    return scores


def soft_vote_share(sqdist: np.ndarray, y_train: np.ndarray) -> np.ndarray:
    """Class-balanced soft neighbour vote: P(positive) when every training capture j votes with exp(-d_j^2).

    A k-NN vote share takes only k + 1 values, so it ranks new captures coarsely (many ties, a
    poor ROC AUC) even where the learnt space orders them well. In LMCA-R's space distances are
    in units of its margin (the hinge of Eq. 3 is 1 in squared distance), so exp(-d^2) has a
    natural scale: it is NCA's stochastic neighbour weight (Goldberger et al. 2004). Each class's
    weights are averaged over its training size, as :func:`balanced_vote_share` does for votes,
    since the new captures' share of positives is unknown. Rows of ``sqdist`` are queries.
    """
    y_train = np.asarray(y_train, dtype=bool)
    if not y_train.any() or y_train.all():
        return np.full(sqdist.shape[0], float(y_train.all()))
    # shifting each row by its smallest distance keeps the largest weight at 1 (no underflow)
    weight = np.exp(-(sqdist - sqdist.min(axis=1, keepdims=True)))
    pos = weight[:, y_train].mean(axis=1)
    neg = weight[:, ~y_train].mean(axis=1)
    return pos / (pos + neg)


def balanced_vote_share(share: np.ndarray, y_train: np.ndarray) -> np.ndarray:
    """The positive vote share with each vote weighted by one over its class's training size.

    With P positive and N negative training captures, a share s of positive votes becomes
    (s / P) / (s / P + (1 - s) / N): the share the vote would have if both classes were equally
    common, which is what a model should assume about captures whose own share of positives it
    does not know (a prior shift: an affordance rare in the training set may be common among new
    captures). It is monotone in s, so it changes which captures are called positive at a
    threshold, never their order (ROC AUC is unchanged).
    """
    y_train = np.asarray(y_train, dtype=bool)
    n_pos, n_neg = int(y_train.sum()), int((~y_train).sum())
    if n_pos == 0 or n_neg == 0:
        return np.asarray(share, dtype=float)
    pos = np.asarray(share, dtype=float) / n_pos
    neg = (1.0 - np.asarray(share, dtype=float)) / n_neg
    return pos / (pos + neg)
