"""train: LMCA-R per affordance over seeded stratified 70/30 splits, CV over c and lambda (SPEC 5).

Reads the latest features artifact (or ``inputs.features=<key>``); writes ``splits.npz``,
``models/<affordance>.npz``, ``results.csv`` and ``predictions.csv`` (docs/ARCHITECTURE.md).
Every (affordance, split) pair is one job of :func:`affordlearn.parallel.parallel_map`.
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
from affordlearn.evaluation.protocol import train_lmca_split
from affordlearn.evaluation.splits import plan_affordance
from affordlearn.parallel import parallel_map
from affordlearn.stages._common import hydra_stage, with_affordance_check

log = logging.getLogger("affordlearn.train")


# --------------------------------------------------------------------------------------------
# Reading the features artifact.

def selected_affordances(cfg: DictConfig, labels: pd.DataFrame, labels_path: Path) -> list[str]:
    """``[cfg.affordance]`` when given (it must be a label column), else every affordance column."""
    available = files.affordance_columns(labels)
    if not available:
        # e.g. the features of unlabelled captures that `predict` extracted are the latest.
        raise AffordlearnError(
            f"{labels_path}: no affordance label columns to train on (unlabelled captures?); "
            "pick a labelled features artifact with inputs.features=<key>"
        )
    chosen = cfg.get("affordance")
    if chosen is None:
        return available
    if chosen not in available:
        raise AffordlearnError(
            f"{labels_path}: no affordance column '{chosen}'; the dataset has: {', '.join(available)}"
        )
    return [str(chosen)]


def _train_job(item: dict[str, Any], X: np.ndarray, model: dict[str, Any]) -> dict[str, Any]:
    started, cpu = time.perf_counter(), time.process_time()
    result = train_lmca_split(X, item["y"], item["train"], item["fold"], model, item["seed"])
    result["seconds"] = time.perf_counter() - started
    result["cpu_seconds"] = time.process_time() - cpu  # robust to other load on the machine
    return result


# --------------------------------------------------------------------------------------------

def run(cfg: DictConfig) -> artifacts.Artifact:
    features = artifacts.resolve_input(cfg, "features")
    X, captures, columns, labels = files.load_features(features)
    labels_path = features.path / "labels.csv"
    affordances = selected_affordances(cfg, labels, labels_path)
    groups = files.group_column(labels, cfg.split.get("group_by"), labels_path, "split.group_by")
    model = OmegaConf.to_container(cfg.lmca, resolve=True)
    split_cfg = OmegaConf.to_container(cfg.split, resolve=True)
    config = {"lmca": model, "split": split_cfg, "seed": int(cfg.seed), "affordances": affordances}

    def build(out: artifacts.Staging) -> None:
        started = time.perf_counter()
        d, D, S = int(model["n_components"]), X.shape[1], int(split_cfg["n_splits"])
        plans, jobs = {}, []
        for affordance in affordances:
            y = files.binary_labels(labels, affordance, labels_path)
            plan = plan_affordance(y, affordance, seed=int(cfg.seed), split_cfg=split_cfg,
                                   n_neighbors=int(model["n_neighbors"]), groups=groups)
            if not y.any():
                plan["status"] = ["no positives"] * S
                out.skip(affordance, "no positives")
            elif all(s != "ok" for s in plan["status"]):
                out.skip(affordance, plan["status"][0])
            plan["y"] = y
            plans[affordance] = plan
            jobs += [(affordance, s) for s in range(S) if plan["status"][s] == "ok"]
        items = [{"y": plans[a]["y"], "train": plans[a]["train"][s], "fold": plans[a]["fold"][s],
                  "seed": plans[a]["seeds"][s]} for a, s in jobs]
        fit_started = time.perf_counter()
        results = parallel_map(partial(_train_job, X=X, model=model), items, n_jobs=int(cfg.n_jobs),
                               desc=f"train LMCA-R ({len(affordances)} affordances x {S} splits)")
        fit_seconds = time.perf_counter() - fit_started
        by_job = dict(zip(jobs, results))

        (out.dir / "models").mkdir()
        result_rows, prediction_rows = [], []
        cs = np.asarray(model["cs"], float)
        n_lams = len(model["lams"]) if model.get("lams") is not None else int(model["n_lams"])
        for affordance in affordances:
            plan = plans[affordance]
            y = plan["y"]
            arrays = {
                # NaN marks a split that did not train (downstream stages drop non-finite maps).
                "L": np.full((S, d, D), np.nan), "c": np.full(S, np.nan), "lam": np.full(S, np.nan),
                "cv_f1": np.full(S, np.nan), "cv_scores": np.full((S, cs.size, n_lams), np.nan),
                "lam_grid": np.full((S, cs.size, n_lams), np.nan), "lam_max": np.full((S, cs.size), np.nan),
                "scaler_mean": np.zeros((S, D)), "scaler_scale": np.ones((S, D)),
            }
            for s in range(S):
                mask = plan["train"][s]
                counts = {"n_train_pos": int(y[mask].sum()), "n_train_neg": int((~y[mask]).sum()),
                          "n_test_pos": int(y[~mask].sum()), "n_test_neg": int((~y[~mask]).sum())}
                row = {"affordance": affordance, "split": s, "status": plan["status"][s], **counts}
                res = by_job.get((affordance, s))
                if res is not None:
                    arrays["L"][s] = res["L"]
                    for key in ("c", "lam", "cv_f1"):
                        arrays[key][s] = res[key]
                    for key in ("cv_scores", "lam_grid", "lam_max"):
                        arrays[key][s] = res[key]
                    arrays["scaler_mean"][s] = res["scaler_mean"]
                    arrays["scaler_scale"][s] = res["scaler_scale"]
                    row.update(res["scores"])
                    row.update({"frac_nonzero": res["frac_nonzero"], "c": res["c"], "lam": res["lam"],
                                "cv_f1": res["cv_f1"]})
                    test_idx = np.flatnonzero(~mask)
                    prediction_rows += [
                        {"affordance": affordance, "split": s, "capture": captures[i],
                         "y_true": int(y[i]), "y_pred": int(p)}
                        for i, p in zip(test_idx, res["y_pred"])
                    ]
                result_rows.append(row)
            if not any(st == "ok" for st in plan["status"]):
                continue  # no model file: the affordance was not trainable (results.csv says why)
            files.write_model(out.dir, affordance, dict(
                **arrays, cs=cs, train=plan["train"], fold=plan["fold"],
                seeds=np.asarray(plan["seeds"], dtype=np.int64), status=np.asarray(plan["status"]),
                y=y, captures=captures, columns=columns,
            ))
        files.write_splits(out.dir, np.stack([plans[a]["train"] for a in affordances]),
                           np.stack([plans[a]["fold"] for a in affordances]), affordances, captures)
        results_frame = files.write_results(out.dir, result_rows, prediction_rows)
        ok = results_frame[results_frame["status"] == "ok"]
        total = time.perf_counter() - started
        out.count(affordances=len(affordances), splits=S, fits=len(jobs),
                  trainable_affordances=int(ok["affordance"].nunique()),
                  cv_grid=int(cs.size * n_lams), cv_folds=int(split_cfg["cv_folds"]))
        cpu_seconds = float(sum(r["cpu_seconds"] for r in results))
        out.note("timing_seconds", {
            "lmca_cv_fits": round(fit_seconds, 2), "total": round(total, 2),
            "per_fit_mean": round(float(np.mean([r["seconds"] for r in results])), 4) if results else None,
            "cpu_in_jobs": round(cpu_seconds, 2), "n_jobs": int(cfg.n_jobs),
        })
        out.note("protocol", "stratified random splits per affordance seeded by (seed, affordance); "
                 "scaler fitted on each training split; c and lambda by mean F1 over the CV folds")
        if len(ok):
            log.info("train: mean test F1 %.3f over %d affordances", ok.groupby("affordance")["f1"].mean().mean(),
                     ok["affordance"].nunique())
        log.info("train: %d LMCA-R CV fits (%d c x %d lambda x %d folds each) in %.1f s on %d workers "
                 "(%.0f CPU s in the jobs)", len(jobs), cs.size, n_lams, int(split_cfg["cv_folds"]), fit_seconds,
                 int(cfg.n_jobs), cpu_seconds)

    art = artifacts.produce(cfg, "train", config=config, inputs={"features": features}, build=build)
    why = artifacts.failure(art)  # kept (results.csv says why), never another stage's input
    if why is not None:
        raise AffordlearnError(f"{art.path}: {why}")
    return art


main = with_affordance_check("train", hydra_stage("train", run))
