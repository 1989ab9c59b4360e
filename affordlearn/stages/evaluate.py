"""evaluate: kNN / SVM / CNN-SVM on the train artifact's splits; Table 1, paper comparison, ablation.

Reads the latest train artifact (or ``inputs.train=<key>``) and the features artifact it was
trained on; the baselines use exactly its training masks and CV folds. Writes
``table1.{csv,md,tex}``, ``paper_comparison.{csv,md,tex}``, ``per_split.csv`` and, with
``ablation=true``, ``ablation.{csv,md,tex}`` (LMCA-R F1 against the projection dimension d,
reusing each split's CV-chosen c and lambda).
"""

from __future__ import annotations

import logging
import time
from functools import partial
from typing import Any

import numpy as np
import pandas as pd
from omegaconf import DictConfig, OmegaConf

from affordlearn import artifacts, files
from affordlearn.errors import AffordlearnError
from affordlearn.evaluation import splits, tables
from affordlearn.evaluation.methods import BASELINES, METHODS, TABLE1, fit_baseline
from affordlearn.evaluation.protocol import lmca_fixed_params
from affordlearn.parallel import parallel_map
from affordlearn.stages._common import hydra_stage, with_affordance_check

log = logging.getLogger("affordlearn.evaluate")

NO_CNN = "not run: no CNN model"
TABLE1_CAPTION = (
    "Affordance classification: test F1 +- its standard error over the splits (Nadeau-Bengio corrected for "
    "overlapping splits), accuracy % in parentheses; LMCA-R also gives the % of features kept. Bold: best F1 "
    "of the row. Arrows on a baseline: LMCA-R is significantly better (down) or worse (up) at alpha = {alpha}, "
    "by the corrected resampled t-test over the splits (average row: Wilcoxon signed-rank test over affordances)."
)


MODEL_ARRAYS = ("train", "fold", "seeds", "status", "c", "lam", "y")


def _baselines_job(item: dict[str, Any], X: np.ndarray, E: np.ndarray | None,
                   params: dict[str, Any]) -> tuple[list[dict], dict[str, dict[str, np.ndarray]]]:
    """One (affordance, split): each baseline fitted (evaluation/methods.fit_baseline); its test
    scores (Table 1's rows) and its fitted state (for transfer and predict)."""
    rows, states = [], {}
    for method in BASELINES:
        features = E if METHODS[method].inputs == "cnn" else X
        if features is None:
            continue
        started, cpu = time.perf_counter(), time.process_time()
        states[method], res = fit_baseline(method, features, item["y"], item["train"], item["fold"], params)
        rows.append({"method": method, "p": res["p"], "cv_f1": res["cv_f1"], **res["scores"],
                     "seconds": time.perf_counter() - started, "cpu_seconds": time.process_time() - cpu})
    return rows, states


def _ablation_job(item: dict[str, Any], X: np.ndarray, model: dict[str, Any]) -> dict[str, Any]:
    scores = lmca_fixed_params(X, item["y"], item["train"], model, item["c"], item["lam"], item["d"], item["seed"])
    return {"d": item["d"], **scores}


def run(cfg: DictConfig) -> artifacts.Artifact:
    train = artifacts.resolve_input(cfg, "train")
    features = artifacts.upstream(cfg.get("outputs_root", "outputs"), train, "features")
    X, captures, _, labels = files.load_features(features)
    labels_path = features.path / "labels.csv"
    trained = list(train.config.get("affordances", []))
    chosen = cfg.get("affordance")
    if chosen is not None and chosen not in trained:
        raise AffordlearnError(f"{train.path}: affordance '{chosen}' was not trained; trained: {', '.join(trained)}")
    affordances = [chosen] if chosen is not None else trained
    if not any(files.model_path(train, a).is_file() for a in affordances):
        raise AffordlearnError(f"{train.path / 'models'}: train artifact {train.key} has no model for "
                               f"{', '.join(affordances) or 'any affordance'} (not trainable: see its results.csv)")
    params = OmegaConf.to_container(cfg.evaluate, resolve=True)
    model = dict(train.config["lmca"])
    ablation = bool(cfg.get("ablation", False))
    config = {"evaluate": params, "ablation": ablation, "affordances": affordances}

    def build(out: artifacts.Staging) -> None:
        started = time.perf_counter()
        E = files.load_cnn(features, captures)
        method_status = {m: "ok" for m in TABLE1}
        if E is None:
            method_status["cnn_svm"] = NO_CNN
            out.note("cnn_svm", NO_CNN)
        models = files.read_models(train, affordances, MODEL_ARRAYS)
        lmca_rows = files.read_results(train)
        lmca_rows = lmca_rows[lmca_rows["affordance"].isin(affordances)]

        jobs, counts, affordance_status, test_train_ratio = [], {}, {}, {}
        for affordance in affordances:
            y = files.binary_labels(labels, affordance, labels_path)
            counts[affordance] = (int(y.sum()), int((~y).sum()))
            if affordance not in models:
                statuses = lmca_rows.loc[lmca_rows["affordance"] == affordance, "status"]
                affordance_status[affordance] = str(statuses.iloc[0]) if len(statuses) else "not trained"
                continue
            m = models[affordance]
            if not np.array_equal(y, m["y"].astype(bool)):
                raise AffordlearnError(f"{labels_path}: labels of '{affordance}' differ from those it was trained on")
            status = [str(s) for s in m["status"]]
            ok_splits = [s for s, st in enumerate(status) if st == "ok"]
            affordance_status[affordance] = "ok" if ok_splits else status[0]
            if ok_splits:
                test_train_ratio[affordance] = splits.test_train_ratio(m["train"], m["status"])
            jobs += [{"affordance": affordance, "split": s, "y": y, "train": m["train"][s], "fold": m["fold"][s],
                      "seed": int(m["seeds"][s]), "c": float(m["c"][s]), "lam": float(m["lam"][s])}
                     for s in ok_splits]

        base_started = time.perf_counter()
        baseline_rows = parallel_map(partial(_baselines_job, X=X, E=E, params=params), jobs,
                                     n_jobs=int(cfg.n_jobs), desc="evaluate baselines (affordance x split)")
        base_seconds = time.perf_counter() - base_started
        rows, fitted = [], {}
        for job, (job_rows, states) in zip(jobs, baseline_rows):
            rows += [{"affordance": job["affordance"], "split": job["split"], **r} for r in job_rows]
            for method, state in states.items():
                fitted.setdefault((method, job["affordance"]), {})[job["split"]] = state
        for (method, affordance), states in fitted.items():
            files.write_fitted(out.dir, method, affordance, states)
        for _, r in lmca_rows[lmca_rows["status"] == "ok"].iterrows():
            rows.append({"affordance": r["affordance"], "split": int(r["split"]), "method": "lmca",
                         **{k: float(r[k]) for k in ("f1", "accuracy", "precision", "recall", "frac_nonzero",
                                                     "cv_f1")}})
        per_split = pd.DataFrame(rows).sort_values(["affordance", "split", "method"], kind="stable")
        cpu_by_method = per_split.groupby("method")["cpu_seconds"].sum().round(2).to_dict() if len(per_split) else {}
        per_split = per_split.drop(columns=["seconds", "cpu_seconds"], errors="ignore")
        files.write_per_split(out.dir, per_split)

        alpha = float(params["alpha"])
        table = tables.table1_frame(per_split, counts, affordance_status, method_status, test_train_ratio, alpha)
        tables.write_table(out.dir, "table1", table, tables.table1_cells(table, method_status),
                           (TABLE1_CAPTION.format(alpha=alpha), "table:affordance-classification"))

        comparison = tables.paper_comparison_frame(table, method_status)
        tables.write_table(out.dir, "paper_comparison", comparison, tables.paper_comparison_cells(comparison), (
            "Average F1 (accuracy %) of this run beside the averages published in Table 1 of "
            "Hjelm et al. (2019), a different dataset.", "table:paper-comparison"))

        ablation_seconds = 0.0
        if ablation:
            dims = [int(d) for d in params["ablation_dims"]]
            trained_d = int(model["n_components"])
            # At the trained d the refit is the train stage's own fit (same estimator, same
            # parameters, deterministic), so its scores are taken from results.csv, not refitted.
            items = [{**job, "d": d} for job in jobs for d in dims if d != trained_d]
            abl_started = time.perf_counter()
            abl = parallel_map(partial(_ablation_job, X=X, model=model), items, n_jobs=int(cfg.n_jobs),
                               desc=f"evaluate ablation (d in {dims})")
            ablation_seconds = time.perf_counter() - abl_started
            columns = ["affordance", "split", "d", "f1", "accuracy", "precision", "recall", "frac_nonzero"]
            parts = [pd.DataFrame([{"affordance": it["affordance"], "split": it["split"], **r}
                                   for it, r in zip(items, abl)], columns=columns)]
            if trained_d in dims:
                parts.append(per_split[per_split["method"] == "lmca"].assign(d=trained_d)[columns])
            abl_frame = pd.concat(parts, ignore_index=True).sort_values(["affordance", "split", "d"], kind="stable")
            abl_frame.to_csv(out.dir / "ablation_per_split.csv", index=False, float_format="%.6g")
            abl_table = tables.ablation_frame(abl_frame, test_train_ratio, alpha)
            tables.write_table(out.dir, "ablation", abl_table, tables.ablation_cells(abl_table), (
                "LMCA-R mean test F1 (with its corrected standard error over the splits) against "
                "the projection dimension d, with each split's CV-chosen c and lambda; Wilcoxon signed-rank p over "
                f"affordances against d = 3, and the affordances significantly better / worse than d = 3 (corrected "
                f"resampled t-test, alpha = {alpha}).", "table:ablation-d"))

        total = time.perf_counter() - started
        out.count(affordances=len(affordances), jobs=len(jobs),
                  trainable_affordances=sum(1 for s in affordance_status.values() if s == "ok"))
        out.note("timing_seconds", {"baselines": round(base_seconds, 2), "ablation": round(ablation_seconds, 2),
                                    "total": round(total, 2), "n_jobs": int(cfg.n_jobs),
                                    "cpu_in_jobs_by_method": cpu_by_method})
        average = table[table["affordance"] == "average"].iloc[0]
        log.info("evaluate: average F1 kNN %.3f, LMCA-R %.3f, SVM %.3f, CNN-SVM %s", average["knn_f1"],
                 average["lmca_f1"], average["svm_f1"],
                 f"{average['cnn_svm_f1']:.3f}" if method_status["cnn_svm"] == "ok" else NO_CNN)
        log.info("evaluate: baselines %.1f s, ablation %.1f s, total %.1f s on %d workers",
                 base_seconds, ablation_seconds, total, int(cfg.n_jobs))

    return artifacts.produce(cfg, "evaluate", config=config, inputs={"train": train, "features": features},
                             build=build)


main = with_affordance_check("evaluate", hydra_stage("evaluate", run))
