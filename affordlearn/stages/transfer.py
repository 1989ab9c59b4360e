"""transfer: score a model trained on one dataset (the synthetic one) on labelled real captures.

``affordlearn transfer captures=<labelled folder>`` (default model: the latest train artifact,
or ``inputs.train=<key>``) featurises the captures as ``predict`` does (extract with the
training features' segment and features config and ``features.reuse_models_from``), then
scores every method on every affordance that has a positive and a negative real object:

- LMCA-R: the 25 split models vote: the mean over splits of each split's vote share in its learnt
  space; positive at ``threshold``. ``lmca_score=soft`` (default): every training capture votes with
  weight exp(-d^2), class-balanced (a continuous score for ROC AUC); ``vote``: the k-NN vote share,
  exactly as ``predict``.
- kNN, SVM, CNN-SVM: for each of the same 25 training splits, the PCA dimension is chosen by CV F1
  on that split's folds (as ``evaluate`` does), the model is fitted on the split and scores the
  real captures; the score is the mean over splits (kNN: vote share, positive at ``threshold``;
  SVM: decision value, positive at 0).
- Always positive and a prevalence-matched coin: expected scores from the real share of positives.

Writes ``transfer.{csv,md,tex}`` (per affordance and average: F1, accuracy, ROC AUC of the score
averaged over the splits; the split models' own scores as mean and standard error over the splits,
and LMCA-R tested against each baseline on them), ``transfer_splits.csv`` (those per split),
``per_object.{csv,md}``, ``leave_one_object_out.{csv,md}`` (each method's mean AUC with one real
object left out in turn), ``scores.csv`` (capture, affordance, method, score, predicted, y_true),
``domain_shift.csv`` (how well each feature group alone tells synthetic from real) and
``figures/transfer.png``, ``figures/domain_shift.png``.
"""

from __future__ import annotations

import logging
import time
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from omegaconf import DictConfig, OmegaConf

from affordlearn import artifacts, files
from affordlearn.errors import AffordlearnError
from affordlearn.evaluation import transfer as tr
from affordlearn.evaluation.protocol import (
    LMCA_SCORES,
    balanced_vote_share,
    baseline_transfer_split,
    lmca_refit_share,
    lmca_vote_share,
    train_lmca_split,
)
from affordlearn.evaluation.splits import plan_affordance, split_seeds
from affordlearn.evaluation.tables import render_latex, render_markdown
from affordlearn.files import affordance_columns, binary_labels, load_cnn, load_features, read_groups
from affordlearn.learn._path import lam_grid
from affordlearn.learn._solver import principal_axes
from affordlearn.parallel import parallel_map
from affordlearn.stages._analysis import save_figure
from affordlearn.stages._common import hydra_stage
from affordlearn.stages._new_captures import aligned, check_align, extract_config, split_vote_shares, trained_features

log = logging.getLogger("affordlearn.transfer")

NO_CNN = "not run: no CNN embedding"


BASELINES = ("knn", "svm", "cnn_svm")


def _baselines_job(item: dict[str, Any], X: np.ndarray, X_new: np.ndarray, E: np.ndarray | None,
                   E_new: np.ndarray | None, params: dict[str, Any], baselines: tuple[str, ...],
                   balanced: bool) -> dict[str, np.ndarray]:
    """One (affordance, split): the baselines (kNN, SVM, CNN-SVM) fitted on the split, scores on the new captures."""
    out = {}
    for method, train_x, new_x in (("knn", X, X_new), ("svm", X, X_new), ("cnn_svm", E, E_new)):
        if method not in baselines or train_x is None or new_x is None:
            continue
        res = baseline_transfer_split("knn" if method == "knn" else "svm", train_x, item["y"], item["train"],
                                      item["fold"], new_x, k=params["knn_neighbors"], C=params["svm_c"],
                                      pca_max_components=params["pca_max_components"], svm_loss=params["svm_loss"])
        out[method] = (balanced_vote_share(res["score"], item["y"][item["train"]])
                       if method == "knn" and balanced else res["score"])
        out[f"{method}_p"] = res["p"]
    return out


def real_labels(labels: pd.DataFrame, trained: list[str], labels_path) -> tuple[dict[str, np.ndarray], list[str]]:
    """The real captures' labels of every trained affordance they have, and the trained ones they lack."""
    available = set(affordance_columns(labels))
    if not available:
        raise AffordlearnError(f"{labels_path}: the captures have no affordance labels; transfer needs a "
                               "labelled folder (labels.csv with affordance columns)")
    present = {a: binary_labels(labels, a, labels_path) for a in trained if a in available}
    return present, [a for a in trained if a not in available]


def _refit_share(X: np.ndarray, y: np.ndarray, X_new: np.ndarray, model: dict[str, Any],
                 choice: tuple[float, float, bool], seed: int, score: str, balanced: bool = False) -> np.ndarray:
    c, value, relative = choice
    return lmca_refit_share(X, y, X_new, model, c, value, seed, score=score, balanced=balanced, relative=relative)


def _validation_job(item: dict[str, Any], X: np.ndarray, X_val: np.ndarray, y: dict[str, np.ndarray],
                    y_val: dict[str, np.ndarray], objects_val: np.ndarray, model: dict[str, Any], seed: int,
                    score: str) -> float:
    """Mean validation AUC of LMCA-R refitted on all synthetic data with one candidate's columns and (c, lambda)."""
    keep = item["keep"]

    def share(affordance: str) -> np.ndarray:
        return _refit_share(X[:, keep], y[affordance], X_val[:, keep], model, item["params"][affordance], seed, score)

    return tr.mean_validation_auc(share, y_val, np.ones(X_val.shape[0], bool), objects_val)


#: Where the shared-groups row's CNN axes come from (``shared_groups.cnn_axes``).
CNN_AXES = ("synthetic", "pooled")


def with_cnn_components(X: np.ndarray, X_new: np.ndarray, E: np.ndarray | None, E_new: np.ndarray | None,
                        train: np.ndarray, n_components: int, axes: str = "synthetic") -> tuple[np.ndarray, np.ndarray]:
    """X and X_new with the first ``n_components`` principal components of the CNN embedding appended.

    ``axes="synthetic"``: the axes are fitted on the training rows ``train`` of E only, as CNN-SVM's
    PCA is; nothing of the new captures enters them. ``axes="pooled"``: each domain (E's training
    rows, and E_new) is centred on its own mean and the axes are fitted on both together, so they
    are the directions along which captures vary within either domain rather than within the
    synthetic one alone; each domain is projected about its own mean. It uses the new captures'
    embeddings, never their labels. ``n_components = 0`` (or no embedding) leaves X and X_new alone.
    """
    if not n_components or E is None or E_new is None:
        return X, X_new
    if axes not in CNN_AXES:
        raise ValueError(f"axes must be one of {', '.join(CNN_AXES)}, not {axes!r}")
    if axes == "synthetic":
        mean, components, _ = principal_axes(E[train], n_components)
        mean_new = mean
    else:
        mean, mean_new = E[train].mean(axis=0), E_new.mean(axis=0)
        _, components, _ = principal_axes(np.vstack([E[train] - mean, E_new - mean_new]), n_components)
    return np.hstack([X, (E - mean) @ components.T]), np.hstack([X_new, (E_new - mean_new) @ components.T])


def _shared_groups_job(item: dict[str, Any], X: np.ndarray, X_new: np.ndarray, keep: np.ndarray,
                       model: dict[str, Any], n_neighbors: int, balanced: bool, score: str,
                       E: np.ndarray | None, E_new: np.ndarray | None, n_cnn: int, cnn_axes: str) -> np.ndarray:
    """One (affordance, split): LMCA-R cross-validated and fitted on the split's training captures using only
    the ``keep`` columns (and ``n_cnn`` CNN components, :func:`with_cnn_components`), exactly as train does on
    all of them; the new captures' vote share (``score``: k-NN or soft vote)."""
    train = item["train"]
    X_keep, X_new_keep = with_cnn_components(X[:, keep], X_new[:, keep], E, E_new, train, n_cnn, cnn_axes)
    res = train_lmca_split(X_keep, item["y"], train, item["fold"], model, item["seed"])
    return lmca_vote_share(X_keep[train], item["y"][train], X_new_keep, res["L"], res["scaler_mean"],
                           res["scaler_scale"], n_neighbors, balanced=balanced, score=score)


def grouped_jobs(jobs: list[dict[str, Any]], groups: np.ndarray, group_by: str, split_cfg: dict[str, Any],
                 seed: int, n_neighbors: int) -> tuple[list[dict[str, Any]], dict[str, str]]:
    """Train's (affordance, split) jobs redrawn with every member of a group (a synthetic object's views)
    on one side of each split and in one CV fold: the plan ``train split.group_by=<group_by>`` draws,
    with train's seed, splits and folds otherwise.

    Returns the jobs of the splits that can train, and per affordance without any the reason.
    """
    grouped_cfg = {**split_cfg, "group_by": group_by}
    redrawn, untrainable = [], {}
    for affordance in dict.fromkeys(job["affordance"] for job in jobs):
        y = next(job["y"] for job in jobs if job["affordance"] == affordance)
        plan = plan_affordance(y, affordance, seed=seed, split_cfg=grouped_cfg, n_neighbors=n_neighbors, groups=groups)
        ok = [s for s, status in enumerate(plan["status"]) if status == "ok"]
        if not ok:
            untrainable[affordance] = str(plan["status"][0])
        redrawn += [{"affordance": affordance, "split": s, "y": y, "train": plan["train"][s], "fold": plan["fold"][s],
                     "seed": int(plan["seeds"][s])} for s in ok]
    return redrawn, untrainable


def shared_groups_lmca(cfg: DictConfig, out: artifacts.Staging, X: np.ndarray, X_real: np.ndarray,
                       groups: list, shift: pd.DataFrame, jobs: list[dict[str, Any]], lmca: dict[str, Any],
                       n_neighbors: int, E: np.ndarray | None, E_real: np.ndarray | None,
                       split_groups: np.ndarray | None, train_config: dict[str, Any]) -> dict[str, dict[int, np.ndarray]] | None:
    """LMCA-R on the feature groups synthetic and real captures share, voted over 25 splits.

    The groups are those whose synthetic-vs-real ROC AUC (``domain_shift.csv``) is at most
    ``shared_groups.max_shift_auc``: a choice made from the features alone, without any real label.
    ``shared_groups.cnn_components`` > 0 appends that many principal components of the CNN embedding
    (CNN-SVM's input) to them, fitted on each split's training captures.
    ``split_groups`` (the synthetic captures' ``shared_groups.group_by`` column, or None: train's own
    splits) redraws train's splits and CV folds with each group on one side (:func:`grouped_jobs`),
    so that c and lambda are chosen on objects the folds did not train on, as the real captures are.
    Returns affordance -> split -> scores, or None (with a note) when no group is shared.
    """
    max_auc = float(cfg.shared_groups.max_shift_auc)
    names = tr.shared_groups(shift, max_auc)
    keep = tr.group_columns(groups, names, X.shape[1])
    if keep.sum() < int(lmca["n_components"]):
        out.note("lmca_invariant", f"not run: the groups with synthetic-vs-real AUC <= {max_auc:g} ({', '.join(names) or 'none'}) "
                 f"hold fewer than n_components={int(lmca['n_components'])} columns")
        return None
    n_cnn, cnn_axes = int(cfg.shared_groups.cnn_components), str(cfg.shared_groups.cnn_axes)
    group_by = cfg.shared_groups.group_by
    if split_groups is not None:
        jobs, untrainable = grouped_jobs(jobs, split_groups, str(group_by), dict(train_config["split"]),
                                         int(train_config["seed"]), n_neighbors)
        for affordance, reason in untrainable.items():
            out.note(f"lmca_invariant_{affordance}", f"no score: with shared_groups.group_by={group_by}, {reason}")
    if n_cnn and (E is None or E_real is None):
        out.note("shared_groups_cnn", f"shared_groups.cnn_components={n_cnn} not used: {NO_CNN}")
        n_cnn = 0
    shares = parallel_map(partial(_shared_groups_job, X=X, X_new=X_real, keep=keep, model=lmca, n_neighbors=n_neighbors,
                                  balanced=cfg.vote == "balanced", score=str(cfg.lmca_score), E=E, E_new=E_real,
                                  n_cnn=n_cnn, cnn_axes=cnn_axes),
                          jobs, n_jobs=int(cfg.n_jobs), desc="transfer LMCA-R on shared groups (affordance x split)")
    scores: dict[str, dict[int, np.ndarray]] = {}
    for job, share in zip(jobs, shares):
        scores.setdefault(job["affordance"], {})[job["split"]] = share
    out.note("shared_groups", {"max_shift_auc": max_auc, "groups": names, "columns": int(keep.sum()),
                               "cnn_components": n_cnn, "cnn_axes": cnn_axes,
                               "group_by": None if group_by is None else str(group_by)})
    log.info("transfer: LMCA-R on the %d groups synthetic and real captures share (AUC <= %g): %s%s",
             len(names), max_auc, ", ".join(names), f", + {n_cnn} CNN components" if n_cnn else "")
    return scores


def cv_chosen_params(model: dict[str, np.ndarray]) -> tuple[float, float, bool]:
    """(c, value, relative): the (c, lambda) the trained splits chose most often (the smaller c, then
    lambda, on ties).

    With train's grid from lam_max every split solves its own lambdas (fractions of its own lam_max),
    so no two splits share a lambda and the most frequent pair would be the first, the least
    regularised. The choice is then counted as (c, lambda / the split's lam_max at c), and returned
    as that fraction (``relative``), for :func:`lmca_refit_share` to resolve on the refit's data.
    """
    ok = np.asarray(model["status"]).astype(str) == "ok"
    c = np.asarray(model["c"], float)[ok]
    lam = np.asarray(model["lam"], float)[ok]
    lam_max = np.asarray(model["lam_max"], float)[ok]  # NaN for a fixed lmca.lams
    relative = bool(np.isfinite(lam_max).all())
    if relative:
        c_index = np.searchsorted(np.asarray(model["cs"], float), c)
        # rounded in log10 so that one grid point's fraction compares equal across splits
        lam = 10.0 ** np.round(np.log10(lam / lam_max[np.arange(c.size), c_index]), 6)
    values, counts = np.unique(np.column_stack([c, lam]), axis=0, return_counts=True)
    chosen_c, chosen_lam = values[int(np.argmax(counts))]
    return float(chosen_c), float(chosen_lam), relative


def choice_text(choice: tuple[float, float, bool]) -> str:
    """``"c,lambda"``, or ``"c,fraction*lam_max"`` for a choice on the grid from lam_max."""
    c, value, relative = choice
    return f"{c:g},{value:g}*lam_max" if relative else f"{c:g},{value:g}"


CHOICES = ("groups", "c_lam")


def check_validation(cfg: DictConfig) -> None:
    """``validation.*``: a one-line error before any work."""
    folds = cfg.validation.folds
    if not isinstance(folds, int) or folds < 0 or folds == 1:
        raise AffordlearnError(f"validation.folds={folds}: expected 0 (off) or an integer >= 2")
    if cfg.vote not in ("plain", "balanced"):
        raise AffordlearnError(f"vote={cfg.vote}: expected plain or balanced")
    if cfg.lmca_score not in LMCA_SCORES:
        raise AffordlearnError(f"lmca_score={cfg.lmca_score}: expected {' or '.join(LMCA_SCORES)}")
    n_cnn = cfg.shared_groups.cnn_components
    if isinstance(n_cnn, bool) or not isinstance(n_cnn, int) or n_cnn < 0:
        raise AffordlearnError(f"shared_groups.cnn_components={n_cnn}: expected an integer >= 0 (0: off)")
    if cfg.shared_groups.cnn_axes not in CNN_AXES:
        raise AffordlearnError(f"shared_groups.cnn_axes={cfg.shared_groups.cnn_axes}: expected {' or '.join(CNN_AXES)}")
    unknown = sorted(set(str(b) for b in cfg.baselines) - set(BASELINES))
    if unknown:
        raise AffordlearnError(f"baselines={list(cfg.baselines)}: choose from {', '.join(BASELINES)} (or [])")
    check_align(str(cfg.align))
    max_auc = cfg.shared_groups.max_shift_auc
    if max_auc is not None and (isinstance(max_auc, bool) or not isinstance(max_auc, (int, float))
                                or not 0.5 <= float(max_auc) <= 1.0):
        raise AffordlearnError(f"shared_groups.max_shift_auc={max_auc}: expected null (off) or a number in [0.5, 1]")
    unknown = sorted(set(str(c) for c in cfg.validation.choose) - set(CHOICES))
    if unknown or not cfg.validation.choose:
        raise AffordlearnError(f"validation.choose={list(cfg.validation.choose)}: choose from {', '.join(CHOICES)}")


def validation_folds(cfg: DictConfig, objects: np.ndarray) -> np.ndarray:
    try:
        return tr.object_folds(objects, int(cfg.validation.folds), int(cfg.seed))
    except ValueError as err:
        raise AffordlearnError(f"validation.folds: {err}") from err


def validated_lmca(cfg: DictConfig, out: artifacts.Staging, X: np.ndarray, X_real: np.ndarray,
                   syn_objects: np.ndarray, objects: np.ndarray, groups: list, y_syn: dict[str, np.ndarray],
                   y_real: dict[str, np.ndarray], models: dict[str, dict], lmca: dict[str, Any]) -> np.ndarray:
    """LMCA-R with feature groups and/or (c, lambda) chosen on real objects other than those it scores.

    The real objects are dealt into ``validation.folds`` folds; each fold's captures are scored by
    LMCA-R refitted on all synthetic data with the choice that did best (mean ROC AUC) on the other
    folds' objects: first which of the most domain-shifted groups to leave out (groups ranked by the
    synthetic-vs-validation diagnostic), then one (c, lambda) of train's grid or each affordance's
    CV choice. The scores are vote shares, balanced as ``vote`` says (as every row's). Returns scores
    (n_real,) per affordance; writes ``validation.csv``.
    """
    vcfg = cfg.validation
    choose = set(str(c) for c in vcfg.choose)
    fold = validation_folds(cfg, objects)
    seed = int(cfg.seed)
    base = {a: cv_chosen_params(models[a]) for a in y_real}
    if lmca.get("lams") is not None:
        grid = [(float(c), float(lam), False) for c in lmca["cs"] for lam in lmca["lams"]]
    else:  # train's grid from lam_max: its fractions, resolved on the refit's data (refit_lam)
        grid = [(float(c), float(fraction), True) for c in lmca["cs"]
                for fraction in lam_grid(1.0, int(lmca["n_lams"]), float(lmca["eps"]))]
    scores = {a: np.full(X_real.shape[0], np.nan) for a in y_real}
    rows = []
    for f in range(int(vcfg.folds)):
        val, test = fold != f, fold == f
        y_val = {a: y[val] for a, y in y_real.items()}
        run_job = partial(_validation_job, X=X, X_val=X_real[val], y=y_syn, y_val=y_val, objects_val=objects[val],
                          model=lmca, seed=seed, score=str(cfg.lmca_score))
        keep_all = np.ones(X.shape[1], bool)
        dropped: list[str] = []
        keep = keep_all
        if "groups" in choose:
            shift = tr.domain_shift_frame(X, X_real[val], syn_objects, objects[val],
                                          [(g.name, g.start, g.stop) for g in groups], n_folds=int(cfg.domain_shift_folds),
                                          n_layouts=int(cfg.domain_shift_layouts), seed=int(cfg.seed))
            candidates = tr.nested_group_drops(shift)
            masks = [keep_all & ~tr.group_columns(groups, drop, X.shape[1]) for drop in candidates]
            # LMCA-R projects to n_components dimensions: it needs at least that many columns
            usable = [i for i, m in enumerate(masks) if m.sum() >= int(lmca["n_components"])]
            candidates, masks = [candidates[i] for i in usable], [masks[i] for i in usable]
            aucs = parallel_map(run_job, [{"keep": m, "params": base} for m in masks], n_jobs=int(cfg.n_jobs),
                                desc=f"transfer validation fold {f + 1}: groups")
            best = int(np.nanargmax(aucs)) if np.any(np.isfinite(aucs)) else 0
            dropped, keep = candidates[best], masks[best]
        params, chosen = base, "cv"
        if "c_lam" in choose:
            options = [base] + [{a: pair for a in y_real} for pair in grid]
            aucs = parallel_map(run_job, [{"keep": keep, "params": o} for o in options], n_jobs=int(cfg.n_jobs),
                                desc=f"transfer validation fold {f + 1}: c, lambda")
            best = int(np.nanargmax(aucs)) if np.any(np.isfinite(aucs)) else 0
            params, chosen = options[best], "cv" if best == 0 else choice_text(grid[best - 1])
        validation_auc = run_job({"keep": keep, "params": params})
        for a in y_real:
            # the vote as every other row casts it (the validation above ranks by AUC, which balancing leaves alone)
            scores[a][test] = _refit_share(X[:, keep], y_syn[a], X_real[test][:, keep], lmca, params[a], seed,
                                           score=str(cfg.lmca_score), balanced=cfg.vote == "balanced")
        rows.append({"fold": f, "scored_objects": ";".join(sorted(set(objects[test]))),
                     "validation_objects": ";".join(sorted(set(objects[val]))),
                     "dropped_groups": ";".join(dropped), "c_lam": chosen, "kept_columns": int(keep.sum()),
                     "validation_auc": validation_auc})
    pd.DataFrame(rows).to_csv(out.dir / "validation.csv", index=False, float_format="%.6g")
    out.note("validation", "LMCA-R, real-validated: refitted on all synthetic data; groups left out and (c, lambda) "
             f"chosen by mean ROC AUC on the other {int(vcfg.folds) - 1} fold(s) of real objects (validation.csv)")
    return scores


def run(cfg: DictConfig) -> artifacts.Artifact:
    if not cfg.get("captures"):
        raise AffordlearnError("transfer needs captures=<folder of labelled captures>")
    check_validation(cfg)
    train = artifacts.resolve_input(cfg, "train", synthetic=True)
    features = trained_features(cfg, train)
    X, captures, columns, labels = load_features(features)
    from affordlearn.stages import extract

    real = extract.run(extract_config(cfg, features))
    X_real, real_captures, real_columns, real_table = load_features(real)
    if not np.array_equal(real_columns, columns):
        raise AffordlearnError(f"{real.path / 'features.npz'}: columns differ from the model's features {features.key}")
    align = str(cfg.align)
    X_real_raw, X_real = X_real, aligned(X_real, X, align)
    objects = real_table["object"].astype(str).to_numpy()
    params = OmegaConf.to_container(cfg.evaluate, resolve=True)
    threshold = float(cfg.threshold)
    n_folds = int(cfg.domain_shift_folds)
    n_layouts = int(cfg.domain_shift_layouts)
    validation = OmegaConf.to_container(cfg.validation, resolve=True)
    shared = OmegaConf.to_container(cfg.shared_groups, resolve=True)
    shared_split_groups = (None if shared["max_shift_auc"] is None else
                           files.group_column(labels, shared["group_by"], features.path / "labels.csv",
                                              "shared_groups.group_by"))
    config = {"threshold": threshold, "vote": str(cfg.vote), "lmca_score": str(cfg.lmca_score), "evaluate": params, "baselines": [str(b) for b in cfg.baselines], "domain_shift_folds": n_folds, "domain_shift_layouts": n_layouts, "seed": int(cfg.seed),
              **({"align": align} if align != "none" else {}),
              **({"validation": validation} if int(validation["folds"]) else {}),
              **({"shared_groups": shared} if shared["max_shift_auc"] is not None else {})}
    n_neighbors = int(train.config.get("lmca", {}).get("n_neighbors", 3))

    def build(out: artifacts.Staging) -> None:
        started = time.perf_counter()
        trained = []
        for affordance in train.config.get("affordances", []):
            if files.model_path(train, affordance).is_file():
                trained.append(affordance)
            else:
                out.skip(affordance, "no model (not trainable in the train artifact)")
        present, absent = real_labels(real_table, trained, real.path / "labels.csv")
        for affordance in absent:
            out.skip(affordance, "no label column in the real captures")
        scored = tr.scored_affordances(present, objects)
        for affordance in present:
            if affordance not in scored:
                out.skip(affordance, "no positive or no negative real object")
        if not scored:
            raise AffordlearnError(f"{real.path / 'labels.csv'}: no trained affordance has both a positive and a "
                                   "negative real object")
        y_real = {a: present[a] for a in scored}
        if int(validation["folds"]):
            validation_folds(cfg, objects)  # too many folds for the objects: say so before any fitting

        E, E_real = load_cnn(features, captures), load_cnn(real, real_captures)
        E_real = aligned(E_real, E, align)
        if align != "none":
            out.note("align", f"{align}: every column of the real captures' features and CNN embedding moved to the "
                     "synthetic captures' mean and standard deviation (no labels used) before any model sees them; "
                     "the domain-shift diagnostic (and so the shared groups) is measured on them as captured")
        baselines = tuple(b for b in BASELINES if b in set(str(b) for b in cfg.baselines))
        methods = [m for m in tr.TRANSFER_METHODS if m == "lmca" or m in baselines]
        if "cnn_svm" in baselines and (E is None or E_real is None):
            methods.remove("cnn_svm")
            out.note("cnn_svm", NO_CNN)
            E = E_real = None

        scores: dict[str, dict[str, np.ndarray]] = {m: {} for m in methods}
        # method -> affordance -> split -> that split model's own score (its mean over splits is scores')
        by_split: dict[str, dict[str, dict[int, np.ndarray]]] = {m: {} for m in methods}
        jobs, models, test_train_ratio = [], {}, {}
        for affordance in scored:
            model = files.read_model(train, affordance, ("L", "scaler_mean", "scaler_scale", "train", "fold", "y",
                                                         "status", "c", "lam", "lam_max", "cs", "captures"))
            if not np.array_equal(model["captures"].astype(str), captures):
                raise AffordlearnError(f"{train.path / 'models' / (affordance + '.npz')}: captures differ from "
                                       f"features artifact {features.key}")
            models[affordance] = model
            seeds = split_seeds(int(train.config["seed"]), affordance, len(model["status"]))
            shares = by_split["lmca"][affordance] = split_vote_shares(X, X_real, model, n_neighbors,
                                                                      balanced=cfg.vote == "balanced",
                                                                      score=str(cfg.lmca_score))
            scores["lmca"][affordance] = (np.mean(list(shares.values()), axis=0) if shares
                                          else np.full(len(X_real), np.nan))
            n_train = np.asarray(model["train"], dtype=bool)[list(shares)].sum(axis=1)
            test_train_ratio[affordance] = float(np.mean((len(model["y"]) - n_train) / n_train)) if shares else np.nan
            jobs += [{"affordance": affordance, "split": s, "y": model["y"].astype(bool), "train": model["train"][s],
                      "fold": model["fold"][s], "seed": int(seeds[s])}
                     for s, status in enumerate(model["status"].astype(str)) if status == "ok"]
        base_started = time.perf_counter()
        results = parallel_map(partial(_baselines_job, X=X, X_new=X_real, E=E, E_new=E_real, params=params,
                                       baselines=tuple(methods), balanced=cfg.vote == "balanced"),
                               [j for j in jobs if baselines],
                               n_jobs=int(cfg.n_jobs), desc="transfer baselines (affordance x split)")
        base_seconds = time.perf_counter() - base_started
        chosen_p = []
        for method in (m for m in methods if m != "lmca"):
            for affordance in scored:
                by_split[method][affordance] = {job["split"]: r[method] for job, r in zip(jobs, results)
                                                if job["affordance"] == affordance}
                scores[method][affordance] = np.mean(list(by_split[method][affordance].values()), axis=0)
            chosen_p += [{"affordance": job["affordance"], "split": job["split"], "method": method,
                          "p": int(r[f"{method}_p"])} for job, r in zip(jobs, results)]
        groups = read_groups(features, X.shape[1])
        syn_objects = labels["object"].astype(str).to_numpy()
        # the shift between the datasets as captured, before any alignment: with every column's mean and
        # SD matched, a linear classifier cannot tell the groups apart by construction, not by merit
        shift = tr.domain_shift_frame(X, X_real_raw, syn_objects, objects,
                                      [(g.name, g.start, g.stop) for g in groups], n_folds=n_folds,
                                      n_layouts=n_layouts, seed=int(cfg.seed))
        shift.to_csv(out.dir / "domain_shift.csv", index=False, float_format="%.6g")
        if shared["max_shift_auc"] is not None:
            invariant = shared_groups_lmca(cfg, out, X, X_real, groups, shift, jobs, dict(train.config["lmca"]),
                                           n_neighbors, E, E_real, shared_split_groups, dict(train.config))
            if invariant is not None:
                by_split["lmca_invariant"] = invariant
                scores["lmca_invariant"] = {a: np.mean(list(invariant[a].values()), axis=0) if a in invariant
                                            else np.full(len(X_real), np.nan) for a in scored}
                methods.append("lmca_invariant")
        if int(validation["folds"]):
            y_syn = {a: models[a]["y"].astype(bool) for a in scored}
            scores["lmca_validated"] = validated_lmca(cfg, out, X, X_real, syn_objects, objects, groups, y_syn, y_real,
                                                      models, dict(train.config["lmca"]))
            methods.append("lmca_validated")
        thresholds = {"lmca": threshold, "knn": threshold, "svm": 0.0, "cnn_svm": 0.0, "lmca_validated": threshold,
                      "lmca_invariant": threshold}

        table = tr.transfer_frame(y_real, objects, scores, thresholds)
        per_split = tr.transfer_split_frame(y_real, by_split, thresholds)
        per_split.to_csv(out.dir / "transfer_splits.csv", index=False, float_format="%.6g")
        table = tr.add_split_uncertainty(table, per_split, methods, test_train_ratio, float(cfg.evaluate.alpha))
        table.to_csv(out.dir / "transfer.csv", index=False, float_format="%.6g")
        header, body = tr.transfer_cells(table, methods)
        (out.dir / "transfer.md").write_text(render_markdown(header, body))
        (out.dir / "transfer.tex").write_text(render_latex(
            header, body, "Synthetic to real: models trained on the synthetic data only, scored on real captures. "
            "Per method F1 / ROC AUC of the score, the mean over the split models (accuracy %), then in brackets "
            "the split models' own F1, mean and standard error over the splits; label-blind baselines F1 "
            "(accuracy %). Bold: best F1 of the row. Arrows: LMCA-R significantly better or worse than the "
            "baseline on the split models' F1 (corrected resampled t-test; average: Wilcoxon over affordances).", "table:synthetic-to-real"))

        predicted = {m: {a: scores[m][a] >= thresholds[m] for a in scored} for m in methods}
        per_object = tr.per_object_frame(y_real, objects, predicted)
        per_object.to_csv(out.dir / "per_object.csv", index=False, float_format="%.6g")
        header, body = tr.per_object_cells(per_object, methods)
        (out.dir / "per_object.md").write_text(render_markdown(header, body))

        robustness = tr.leave_one_object_out_frame(y_real, objects, {m: scores[m] for m in methods})
        robustness.to_csv(out.dir / "leave_one_object_out.csv", index=False, float_format="%.6g")
        header, body = tr.leave_one_object_out_cells(robustness, methods)
        (out.dir / "leave_one_object_out.md").write_text(render_markdown(header, body))
        out.note("leave_one_object_out", {m: None if r is None else [round(r[0], 4), round(r[1], 4)]
                                          for m, r in tr.leave_one_object_out_ranges(robustness, methods).items()})

        long = [{"capture": c, "object": o, "affordance": a, "method": m, "score": float(scores[m][a][i]),
                 "predicted": int(predicted[m][a][i]), "y_true": int(y_real[a][i])}
                for m in methods for a in scored for i, (c, o) in enumerate(zip(real_captures, objects))]
        pd.DataFrame(long).to_csv(out.dir / "scores.csv", index=False, float_format="%.6g")
        pd.DataFrame(chosen_p, columns=["affordance", "split", "method", "p"]).to_csv(
            out.dir / "baseline_pca.csv", index=False)


        from affordlearn.analysis.figures import domain_shift_bars, transfer_auc_bars

        rows = table[table["affordance"] != "average"]
        fig = transfer_auc_bars(list(rows["affordance"]), {m: tr.TRANSFER_METHODS[m] for m in methods},
                                rows[[f"{m}_auc" for m in methods]].to_numpy(float),
                                rows[[f"{m}_f1" for m in methods]].to_numpy(float),
                                rows["always_positive_f1"].to_numpy(float))
        save_figure(fig, out.dir / "figures" / "transfer", formats=("png",))
        per_group = shift[shift["group"] != "all"]
        save_figure(domain_shift_bars(list(per_group["group"]), per_group["auc"].to_numpy(float)),
                    out.dir / "figures" / "domain_shift", formats=("png",))

        average = table[table["affordance"] == "average"].iloc[0]
        summary = {m: {"f1": round(float(average[f"{m}_f1"]), 4), "auc": round(float(average[f"{m}_auc"]), 4),
                       "accuracy": round(float(average[f"{m}_accuracy"]), 4)} for m in [*methods, *tr.BLIND]}
        out.note("captures", str(Path(str(cfg.captures)).expanduser().resolve()))
        out.note("average", summary)
        out.note("method", f"LMCA-R: mean over the 25 split models of the {cfg.lmca_score} vote share; kNN/SVM/"
                 "CNN-SVM: each split's model with its CV-chosen PCA dimension, score averaged over the splits")
        out.note("timing_seconds", {"baselines": round(base_seconds, 2),
                                    "total": round(time.perf_counter() - started, 2), "n_jobs": int(cfg.n_jobs)})
        out.count(captures=int(real_captures.size), objects=int(np.unique(objects).size), affordances=len(scored),
                  baseline_fits=len(jobs))
        log.info("transfer: %d captures of %d objects, %d affordances; mean AUC / F1: %s; always-positive F1 %.3f",
                 real_captures.size, np.unique(objects).size, len(scored),
                 ", ".join(f"{tr.TRANSFER_METHODS[m]} {summary[m]['auc']:.3f} / {summary[m]['f1']:.3f}"
                           for m in methods), summary["always_positive"]["f1"])

    return artifacts.produce(cfg, "transfer", config=config, inputs={"train": train, "features": real},
                             build=build)


main = hydra_stage("transfer", run)
