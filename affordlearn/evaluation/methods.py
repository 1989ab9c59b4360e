"""The one method registry: every method that evaluate, transfer and predict fit and score.

A method is fitted on one split (features, labels, the split's training rows and CV folds) into a
fitted state, a dict of plain arrays (written as NPZ by ``files.write_fitted``, never pickled), and
:func:`score` gives any rows their continuous score from that state alone; a capture is called
positive when its score reaches the method's ``threshold``.

- ``lmca``: LMCA-R on all columns; fitted by ``train`` (its ``models/<aff>.npz`` is the state,
  :func:`lmca_state` reads one split of it). Scored by the class-balanced soft vote in the learnt
  space (:func:`~affordlearn.evaluation.protocol.soft_vote_share`).
- ``knn``, ``svm``, ``cnn_svm``: the paper's baselines, PCA dimension chosen by CV F1 on the
  split's folds (:func:`fit_baseline`). kNN scores by the class-balanced k-NN vote share, the SVMs
  by their decision value.
- ``lmca_shared``: LMCA-R cross-validated on the split over the feature groups synthetic and real
  captures share (chosen label-free from the batch being scored) and the first principal
  components of the CNN embedding (:func:`fit_lmca_shared`), scored as ``lmca``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from affordlearn.evaluation.metrics import binary_scores
from affordlearn.evaluation.protocol import balanced_vote_share, soft_vote_share, train_lmca_split
from affordlearn.evaluation.splits import folds_to_indices

# The fitting and scoring functions import baselines (scikit-learn) and learn/ (numba) where they run:
# the registry alone is what the tables and the report import, and they fit nothing.


@dataclass(frozen=True)
class Method:
    id: str
    name: str         # in every table, figure and report
    threshold: float  # positive when the score reaches it
    inputs: str       # "features", "cnn" (the CNN embedding) or "features+cnn"


METHODS: dict[str, Method] = {m.id: m for m in (
    Method("lmca", "LMCA-R", 0.5, "features"),
    Method("knn", "kNN", 0.5, "features"),
    Method("svm", "SVM", 0.0, "features"),
    Method("cnn_svm", "CNN-SVM", 0.0, "cnn"),
    Method("lmca_shared", "LMCA-R shared", 0.5, "features+cnn"),
)}
#: Table 1's methods in its column order (the paper's).
TABLE1 = ("knn", "lmca", "svm", "cnn_svm")
#: The baselines evaluate fits and writes (``fitted/<method>/<affordance>.npz``).
BASELINES = ("knn", "svm", "cnn_svm")


def check_methods(names, key: str) -> list[str]:
    """The method ids ``names``, each checked against the registry (ValueError naming ``key``)."""
    names = [str(n) for n in names]
    unknown = [n for n in names if n not in METHODS]
    if unknown:
        raise ValueError(f"{key}: unknown method {', '.join(unknown)}; choose from {', '.join(METHODS)}")
    return names


def names(ids) -> dict[str, str]:
    """id -> display name, in the order given."""
    return {m: METHODS[m].name for m in ids}


# ---------------------------------------------------------------------------------------------
# fitting

def fit_baseline(method: str, X: np.ndarray, y: np.ndarray, train: np.ndarray, fold: np.ndarray,
                 params: Mapping[str, Any]) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """kNN / SVM / CNN-SVM (``X``: the features or the CNN embedding) on one split.

    The PCA dimension p is chosen by mean CV F1 over the split's folds on its standardised
    training rows (the smallest p on ties); the test rows' predictions are the CV refit's at p
    (Table 1). The fitted state: the training rows' scaler, the PCA at p fitted on them and, for
    kNN, the training rows in that space; for the SVMs the weights of the decision function.

    Returns (state, {"p", "cv_f1", "y_pred" [the split's test rows], "scores"}).
    """
    from sklearn.preprocessing import StandardScaler

    from affordlearn.evaluation.baselines import cross_validated_baseline, pca_grid

    kind = "knn" if method == "knn" else "svm"
    train = np.asarray(train, dtype=bool)
    y = np.asarray(y, dtype=bool)
    scaler = StandardScaler().fit(X[train])
    Xs_train, Xs_test = scaler.transform(X[train]), scaler.transform(X[~train])
    k, C, loss = int(params["knn_neighbors"]), float(params["svm_c"]), str(params["svm_loss"])
    result = cross_validated_baseline(kind, Xs_train, y[train], Xs_test, folds_to_indices(np.asarray(fold)[train]),
                                      pca_grid(X.shape[1], int(params["pca_max_components"])), k=k, C=C, loss=loss)
    state = _baseline_state(kind, Xs_train, y[train], result.p, C=C, loss=loss)
    state.update(scaler_mean=scaler.mean_.astype(float), scaler_scale=scaler.scale_.astype(float),
                 k=np.asarray(k))
    info = {"p": result.p, "cv_f1": float(np.max(result.cv_f1)), "y_pred": result.y_pred,
            "scores": binary_scores(y[~train], result.y_pred)}
    return state, info


def _baseline_state(kind: str, Xs_train: np.ndarray, y_train: np.ndarray, p: int, *, C: float,
                    loss: str) -> dict[str, np.ndarray]:
    """The baseline fitted on all training rows at PCA dimension p (0: none), as arrays: the PCA's mean
    and axes, and kNN's training rows in that space or the SVM's weights (one class: that class's
    constant decision value, +1 or -1)."""
    from affordlearn.evaluation.baselines import l2svm_fit_kernel
    from affordlearn.learn._solver import principal_axes

    D = Xs_train.shape[1]
    mean, components = np.zeros(D), np.zeros((0, D))
    Z = np.asarray(Xs_train, dtype=np.float64)
    if int(p) > 0:
        mean, components, _ = principal_axes(Z, int(p))
        Z = (Z - mean) @ components.T
    state = {"p": np.asarray(int(p)), "pca_mean": mean, "pca_components": components, "y_train": y_train}
    if kind == "knn":
        state["Z_train"] = Z
        return state
    if y_train.all() or not y_train.any():  # one class: that class everywhere
        state.update(w=np.zeros(Z.shape[1]), b=np.asarray(1.0 if y_train[0] else -1.0))
        return state
    if loss == "hinge":
        from sklearn.svm import SVC

        svc = SVC(kernel="precomputed", C=C).fit(Z @ Z.T, y_train.astype(int))
        beta = np.zeros(Z.shape[0])
        beta[svc.support_] = svc.dual_coef_[0]
        b = float(svc.intercept_[0])
    else:
        beta, b = l2svm_fit_kernel(Z @ Z.T, np.where(y_train, 1.0, -1.0), C)
    state.update(w=Z.T @ beta, b=np.asarray(b))  # w.z + b = sum_i beta_i <z_i, z> + b
    return state


def lmca_state(X: np.ndarray, model: Mapping[str, np.ndarray], split: int) -> dict[str, np.ndarray]:
    """One split of a train artifact's LMCA-R model (``models/<aff>.npz``) as a fitted state over X."""
    train = np.asarray(model["train"][split], dtype=bool)
    return _lmca_fitted(X[train], np.asarray(model["y"], bool)[train], model["L"][split], model["scaler_mean"][split],
                        model["scaler_scale"][split])


def _lmca_fitted(X_train, y_train, L, scaler_mean, scaler_scale, **extra) -> dict[str, np.ndarray]:
    L = np.asarray(L, dtype=float)
    scale = np.where(np.asarray(scaler_scale) == 0.0, 1.0, scaler_scale)
    return {"L": L, "scaler_mean": np.asarray(scaler_mean, float), "scaler_scale": np.asarray(scale, float),
            "Z_train": ((X_train - scaler_mean) / scale) @ L.T, "y_train": np.asarray(y_train, bool), **extra}


def cnn_components(E_train: np.ndarray, n_components: int) -> tuple[np.ndarray, np.ndarray]:
    """(mean, components): the first principal axes of the training rows' CNN embeddings."""
    from affordlearn.learn._solver import principal_axes

    mean, components, _ = principal_axes(E_train, int(n_components))
    return mean, components


def shared_inputs(X: np.ndarray, E: np.ndarray | None, state: Mapping[str, np.ndarray]) -> np.ndarray:
    """``lmca_shared``'s columns: the kept feature columns, then the CNN components."""
    X = np.asarray(X)[:, np.asarray(state["keep"], bool)]
    components = np.asarray(state["cnn_components"])
    if not components.shape[0]:
        return X
    return np.hstack([X, (E - state["cnn_mean"]) @ components.T])


def fit_lmca_shared(X: np.ndarray, E: np.ndarray | None, y: np.ndarray, train: np.ndarray, fold: np.ndarray,
                    seed: int, keep: np.ndarray, n_cnn: int, lmca: Mapping[str, Any]) -> dict[str, np.ndarray]:
    """LMCA-R cross-validated on one split over the ``keep`` columns and ``n_cnn`` CNN components
    (fitted on the split's training rows, as CNN-SVM's PCA is), exactly as train fits all columns."""
    train = np.asarray(train, dtype=bool)
    D_cnn = 0 if E is None else E.shape[1]
    mean, components = (np.zeros(D_cnn), np.zeros((0, D_cnn))) if not n_cnn or E is None else cnn_components(E[train], n_cnn)
    inputs = {"keep": np.asarray(keep, bool), "cnn_mean": mean, "cnn_components": components}
    Xk = shared_inputs(X, E, inputs)
    res = train_lmca_split(Xk, y, train, fold, lmca, seed)
    return _lmca_fitted(Xk[train], np.asarray(y, bool)[train], res["L"], res["scaler_mean"], res["scaler_scale"],
                        **inputs, c=np.asarray(res["c"]), lam=np.asarray(res["lam"]))


# ---------------------------------------------------------------------------------------------
# scoring

def score(method: str, state: Mapping[str, np.ndarray], X: np.ndarray, E: np.ndarray | None) -> np.ndarray:
    """The continuous score of rows (features X, CNN embedding E) from one fitted state."""
    from affordlearn.evaluation.baselines import squared_distances
    from affordlearn.learn._lmca import distance_vote_shares

    if method in ("lmca", "lmca_shared"):
        inputs = shared_inputs(X, E, state) if method == "lmca_shared" else X
        Z = ((inputs - state["scaler_mean"]) / state["scaler_scale"]) @ np.asarray(state["L"]).T
        return soft_vote_share(squared_distances(Z, state["Z_train"]), state["y_train"])
    Z = ((E if METHODS[method].inputs == "cnn" else X) - state["scaler_mean"]) / state["scaler_scale"]
    if int(state["p"]) > 0:
        Z = (Z - state["pca_mean"]) @ np.asarray(state["pca_components"]).T
    if method == "knn":
        share = distance_vote_shares(squared_distances(Z, state["Z_train"]), state["y_train"], int(state["k"]))[:, 1]
        return balanced_vote_share(share, state["y_train"])
    return Z @ state["w"] + float(state["b"])

