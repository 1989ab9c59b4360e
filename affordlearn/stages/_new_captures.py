"""What predict and transfer share: new captures featurised exactly as a train artifact's training
captures were (pipeline.extract_config), and every registered method's split models scoring them
(:func:`split_scores`), through evaluation/methods.py. Transfer is predict scored against labels.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from omegaconf import DictConfig, OmegaConf

from affordlearn import artifacts, files, pipeline
from affordlearn.errors import AffordlearnError
from affordlearn.evaluation import methods as mt
from affordlearn.evaluation import shared_groups as sg
from affordlearn.parallel import parallel_map

NO_CNN = "not run: no CNN embedding"
MODEL_ARRAYS = ("L", "scaler_mean", "scaler_scale", "train", "fold", "y", "status", "seeds", "captures")


@dataclass
class Batch:
    """The training captures (X, E, their objects) and the new ones, as every method sees them."""

    X: np.ndarray
    E: np.ndarray | None
    objects: np.ndarray
    X_new: np.ndarray
    E_new: np.ndarray | None
    new_objects: np.ndarray
    new_captures: np.ndarray
    new_labels: pd.DataFrame  # the new captures' labels.csv (object, and affordances when labelled)
    labels: pd.DataFrame      # the training captures' labels.csv
    labels_path: Path
    groups: list               # the features' named column groups


def load_batch(cfg: DictConfig, train: artifacts.Artifact) -> tuple[Batch, artifacts.Artifact]:
    """(the batch, the new captures' features artifact): extract run on ``captures`` as the model's
    captures were."""
    features = pipeline.trained_features(cfg, train)
    X, captures, columns, labels = files.load_features(features)
    new = pipeline.extract(pipeline.extract_config(cfg, features))
    X_new, new_captures, new_columns, new_table = files.load_features(new)
    if not np.array_equal(new_columns, columns):
        raise AffordlearnError(f"{new.path / 'features.npz'}: columns differ from the model's features {features.key}")
    batch = Batch(X, files.load_cnn(features, captures), labels["object"].astype(str).to_numpy(), X_new,
                  files.load_cnn(new, new_captures), new_table["object"].astype(str).to_numpy(), new_captures,
                  new_table, labels, features.path / "labels.csv", files.read_groups(features, X.shape[1]))
    return batch, new


def domain_shift(cfg: DictConfig, batch: Batch) -> pd.DataFrame:
    """How well each feature group alone tells the training captures from the new ones (no labels)."""
    shared = cfg.lmca_shared
    return sg.domain_shift_frame(batch.X, batch.X_new, batch.objects, batch.new_objects,
                                 [(g.name, g.start, g.stop) for g in batch.groups], n_folds=int(shared.shift_folds),
                                 n_layouts=int(shared.shift_layouts), seed=int(cfg.seed))


def _jobs(models: dict[str, dict]) -> list[dict[str, Any]]:
    """train's (affordance, split) jobs: every split that trained."""
    return [{"affordance": a, "split": s, "y": m["y"].astype(bool), "train": m["train"][s], "fold": m["fold"][s],
             "seed": int(m["seeds"][s])}
            for a, m in models.items() for s, status in enumerate(m["status"].astype(str))
            if status == "ok" and np.all(np.isfinite(m["L"][s]))]


def _baseline_job(item: dict[str, Any], method: str, X: np.ndarray, params: dict[str, Any]) -> dict[str, np.ndarray]:
    return mt.fit_baseline(method, X, item["y"], item["train"], item["fold"], params)[0]


def _shared_job(item: dict[str, Any], X: np.ndarray, E: np.ndarray | None, keep: np.ndarray, n_cnn: int,
                lmca: dict[str, Any]) -> dict[str, np.ndarray]:
    return mt.fit_lmca_shared(X, E, item["y"], item["train"], item["fold"], item["seed"], keep, n_cnn, lmca)


def _fit(jobs, fn, n_jobs: int, desc: str) -> dict[str, dict[int, dict[str, np.ndarray]]]:
    states: dict[str, dict[int, dict[str, np.ndarray]]] = {}
    for job, state in zip(jobs, parallel_map(fn, jobs, n_jobs=n_jobs, desc=desc)):
        states.setdefault(job["affordance"], {})[job["split"]] = state
    return states


def baselines_source(cfg: DictConfig, train: artifacts.Artifact) -> artifacts.Artifact | None:
    """The evaluate artifact made from ``train`` with this ``evaluate`` config, whose fitted baselines
    transfer and predict score with (None: there is none, they are fitted here the same way)."""
    evaluate = artifacts.resolve_input(cfg, "evaluate", required=False, built_from=train)
    params = OmegaConf.to_container(cfg.evaluate, resolve=True)
    return evaluate if evaluate is not None and evaluate.config.get("evaluate") == params else None


def fitted_states(cfg: DictConfig, out: artifacts.Staging, method: str, batch: Batch, train: artifacts.Artifact,
                  evaluate: artifacts.Artifact | None, models: dict[str, dict],
                  shift: pd.DataFrame | None) -> dict[str, dict[int, dict[str, np.ndarray]]]:
    """affordance -> split -> the fitted state of ``method`` (evaluation/methods.py), each fitted once:
    LMCA-R's from train's models, the baselines' from the evaluate artifact made from ``train`` (fitted
    here, the same way, only when there is none with this config), ``lmca_shared``'s here (its groups
    are chosen against this batch)."""
    if method == "lmca":
        return {a: {job["split"]: mt.lmca_state(batch.X, m, job["split"]) for job in _jobs({a: m})}
                for a, m in models.items()}
    n_jobs = int(cfg.n_jobs)
    if method in mt.BASELINES:
        params = OmegaConf.to_container(cfg.evaluate, resolve=True)
        usable = evaluate is not None
        states = {a: files.read_fitted(evaluate, method, a) for a in models} if usable else {}
        missing = {a: m for a, m in models.items() if not states.get(a)}
        X = batch.E if mt.METHODS[method].inputs == "cnn" else batch.X
        if missing:
            states.update(_fit(_jobs(missing), partial(_baseline_job, method=method, X=X, params=params), n_jobs,
                               f"{method} (affordance x split)"))
        out.note(f"fitted_{method}", f"evaluate {evaluate.key}" + (f"; fitted here: {', '.join(missing)}" if missing else "")
                 if usable else "fitted here (no evaluate artifact of this train artifact with this evaluate config)")
        return {a: states[a] for a in models}
    shared = cfg.lmca_shared
    lmca = dict(train.config["lmca"])
    max_auc = float(shared.max_shift_auc)
    names = sg.shared_groups(shift, max_auc)
    keep = sg.group_columns(batch.groups, names, batch.X.shape[1])
    if keep.sum() < int(lmca["n_components"]):
        out.note("lmca_shared", f"not run: the groups with synthetic-vs-new AUC <= {max_auc:g} ({', '.join(names) or 'none'}) "
                 f"hold fewer than n_components={int(lmca['n_components'])} columns")
        return {}
    n_cnn = int(shared.cnn_components)
    if n_cnn and (batch.E is None or batch.E_new is None):
        out.note("lmca_shared_cnn", f"lmca_shared.cnn_components={n_cnn} not used: {NO_CNN}")
        n_cnn = 0
    jobs = _jobs(models)
    group_by = shared.group_by
    if group_by is not None:
        split_groups = files.group_column(batch.labels, str(group_by), batch.labels_path, "lmca_shared.group_by")
        jobs, untrainable = sg.grouped_jobs(jobs, split_groups, str(group_by), dict(train.config["split"]),
                                         int(train.config["seed"]), int(lmca["n_neighbors"]))
        for affordance, reason in untrainable.items():
            out.note(f"lmca_shared_{affordance}", f"no score: with lmca_shared.group_by={group_by}, {reason}")
    states = _fit(jobs, partial(_shared_job, X=batch.X, E=batch.E, keep=keep, n_cnn=n_cnn, lmca=lmca), n_jobs,
                  "LMCA-R shared (affordance x split)")
    for affordance, by_split in states.items():
        files.write_fitted(out.dir, method, affordance, by_split)
    out.note("lmca_shared", {"max_shift_auc": max_auc, "groups": names, "columns": int(keep.sum()),
                             "cnn_components": n_cnn, "group_by": None if group_by is None else str(group_by),
                             "chosen_against": "the batch itself: the domain-shift diagnostic of the training "
                                               "captures against these captures' features (no labels)"})
    return states


def split_scores(cfg: DictConfig, out: artifacts.Staging, method: str, batch: Batch, train: artifacts.Artifact,
                 evaluate: artifacts.Artifact | None, models: dict[str, dict], shift: pd.DataFrame | None
                 ) -> dict[str, dict[int, np.ndarray]]:
    """affordance -> split -> that split model's score of every new capture (its mean over splits is
    the method's score). An affordance the method could not fit is absent."""
    if mt.METHODS[method].inputs == "cnn" and (batch.E is None or batch.E_new is None):
        out.note(method, NO_CNN)
        return {}
    states = fitted_states(cfg, out, method, batch, train, evaluate, models, shift)
    return {a: {s: mt.score(method, state, batch.X_new, batch.E_new) for s, state in by_split.items()}
            for a, by_split in states.items()}


def mean_score(by_split: dict[int, np.ndarray], n: int) -> np.ndarray:
    """The mean over the split models (NaN when none scored)."""
    return np.mean(list(by_split.values()), axis=0) if by_split else np.full(n, np.nan)
