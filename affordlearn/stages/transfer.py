"""transfer: predict on labelled captures, scored against their labels.

``affordlearn transfer captures=<labelled folder>`` (default model: the latest train artifact,
or ``inputs.train=<key>``) featurises the captures as ``predict`` does and scores them with every
method of ``methods`` exactly as ``predict method=<id>`` would (stages/_new_captures.split_scores:
each split model's score, averaged over the splits), on every affordance with a positive and a
negative real object, beside always answering yes and a prevalence-matched coin.

Writes ``transfer.{csv,md}`` (per affordance and average: F1, accuracy, ROC AUC of the mean
score; the split models' own scores as mean and standard error over the splits, and LMCA-R tested
against each method on them), ``transfer_splits.csv``, ``per_object.{csv,md}``,
``leave_one_object_out.{csv,md}`` (each method's mean AUC with one real object left out in turn),
``scores.csv``, ``domain_shift.csv`` and ``figures/transfer.png``, ``figures/domain_shift.png``.
"""

from __future__ import annotations

import logging
import time
from pathlib import Path

import numpy as np
import pandas as pd
from omegaconf import DictConfig, OmegaConf

from affordlearn import artifacts, files
from affordlearn.errors import AffordlearnError
from affordlearn.evaluation import methods as mt
from affordlearn.evaluation import splits
from affordlearn.evaluation import transfer as tr
from affordlearn.evaluation.tables import write_table
from affordlearn.stages._analysis import save_figure
from affordlearn.stages._common import hydra_stage
from affordlearn.stages._new_captures import (
    MODEL_ARRAYS,
    baselines_source,
    domain_shift,
    load_batch,
    mean_score,
    split_scores,
)

log = logging.getLogger("affordlearn.transfer")


def real_labels(labels: pd.DataFrame, trained: list[str], labels_path) -> tuple[dict[str, np.ndarray], list[str]]:
    """The real captures' labels of every trained affordance they have, and the trained ones they lack."""
    available = set(files.affordance_columns(labels))
    if not available:
        raise AffordlearnError(f"{labels_path}: the captures have no affordance labels; transfer needs a "
                               "labelled folder (labels.csv with affordance columns)")
    present = {a: files.binary_labels(labels, a, labels_path) for a in trained if a in available}
    return present, [a for a in trained if a not in available]


def run(cfg: DictConfig) -> artifacts.Artifact:
    if not cfg.get("captures"):
        raise AffordlearnError("transfer needs captures=<folder of labelled captures>")
    try:
        methods = mt.check_methods(cfg.methods, "methods")
    except ValueError as err:
        raise AffordlearnError(str(err)) from None
    train = artifacts.resolve_input(cfg, "train", synthetic=True)
    trained_on = artifacts.dataset_of(cfg.get("outputs_root", "outputs"), train)
    if Path(trained_on).resolve() == Path(str(cfg.captures)).expanduser().resolve():
        # a model scored on its own training captures measures nothing about transfer
        raise AffordlearnError(f"captures={cfg.captures}: train artifact {train.key} was trained on these captures; "
                               "transfer scores a model on captures it never saw (name another: inputs.train=<key>)")
    batch, real = load_batch(cfg, train)
    evaluate = baselines_source(cfg, train) if set(methods) & set(mt.BASELINES) else None
    objects = batch.new_objects
    config = {"methods": methods, "evaluate": OmegaConf.to_container(cfg.evaluate, resolve=True),
              "lmca_shared": OmegaConf.to_container(cfg.lmca_shared, resolve=True), "seed": int(cfg.seed)}

    def build(out: artifacts.Staging) -> None:
        started = time.perf_counter()
        trained = []
        for affordance in train.config.get("affordances", []):
            if files.model_path(train, affordance).is_file():
                trained.append(affordance)
            else:
                out.skip(affordance, "no model (not trainable in the train artifact)")
        present, absent = real_labels(batch.new_labels, trained, real.path / "labels.csv")
        for affordance in absent:
            out.skip(affordance, "no label column in the real captures")
        scored = tr.scored_affordances(present)
        for affordance in present:
            if affordance not in scored:
                out.skip(affordance, "no positive or no negative real object")
        if not scored:
            raise AffordlearnError(f"{real.path / 'labels.csv'}: no trained affordance has both a positive and a "
                                   "negative real object")
        y_real = {a: present[a] for a in scored}
        models = files.read_models(train, scored, MODEL_ARRAYS, batch.labels["capture"].astype(str).to_numpy())
        # the shift between the datasets as captured: the diagnostic table, and lmca_shared's groups
        shift = domain_shift(cfg, batch)
        shift.to_csv(out.dir / "domain_shift.csv", index=False, float_format="%.6g")

        by_split, seconds = {}, {}
        for method in methods:
            method_started = time.perf_counter()
            by_split[method] = split_scores(cfg, out, method, batch, train, evaluate, models, shift)
            seconds[method] = round(time.perf_counter() - method_started, 2)
        methods_run = [m for m in methods if by_split[m]]
        n = len(objects)
        scores = {m: {a: mean_score(by_split[m].get(a, {}), n) for a in scored} for m in methods_run}
        thresholds = {m: mt.METHODS[m].threshold for m in methods_run}
        test_train_ratio = {a: splits.test_train_ratio(m["train"], m["status"]) for a, m in models.items()}

        table = tr.transfer_frame(y_real, objects, scores, thresholds)
        per_split = tr.transfer_split_frame(y_real, {m: by_split[m] for m in methods_run}, thresholds)
        per_split.to_csv(out.dir / "transfer_splits.csv", index=False, float_format="%.6g")
        table = tr.add_split_uncertainty(table, per_split, methods_run, test_train_ratio, float(cfg.evaluate.alpha))
        write_table(out.dir, "transfer", table, tr.transfer_cells(table, methods_run))

        predicted = {m: {a: scores[m][a] >= thresholds[m] for a in scored} for m in methods_run}
        per_object = tr.per_object_frame(y_real, objects, predicted)
        write_table(out.dir, "per_object", per_object, tr.per_object_cells(per_object, methods_run))

        robustness = tr.leave_one_object_out_frame(y_real, objects, scores)
        write_table(out.dir, "leave_one_object_out", robustness, tr.leave_one_object_out_cells(robustness, methods_run))
        out.note("leave_one_object_out", {m: None if r is None else [round(r[0], 4), round(r[1], 4)]
                                          for m, r in tr.leave_one_object_out_ranges(robustness, methods_run).items()})

        long = [{"capture": c, "object": o, "affordance": a, "method": m, "score": float(scores[m][a][i]),
                 "predicted": int(predicted[m][a][i]), "y_true": int(y_real[a][i])}
                for m in methods_run for a in scored for i, (c, o) in enumerate(zip(batch.new_captures, objects))]
        long = pd.DataFrame(long)
        long.to_csv(out.dir / "scores.csv", index=False, float_format="%.6g")
        # an object judged by all its views (the mean of their scores): the same table, one row per object
        by_object = tr.transfer_frame(*tr.pooled_by_object(long, thresholds), thresholds)
        write_table(out.dir, "transfer_objects", by_object, tr.transfer_cells(by_object, methods_run, unit="objects"))

        from affordlearn.analysis.figures import domain_shift_bars, transfer_auc_bars

        rows = table[table["affordance"] != "average"]
        fig = transfer_auc_bars(list(rows["affordance"]), mt.names(methods_run),
                                rows[[f"{m}_auc" for m in methods_run]].to_numpy(float),
                                rows[[f"{m}_f1" for m in methods_run]].to_numpy(float),
                                rows["always_positive_f1"].to_numpy(float))
        save_figure(fig, out.dir / "figures" / "transfer", formats=("png",))
        per_group = shift[shift["group"] != "all"]
        save_figure(domain_shift_bars(list(per_group["group"]), per_group["auc"].to_numpy(float)),
                    out.dir / "figures" / "domain_shift", formats=("png",))

        average = table[table["affordance"] == "average"].iloc[0]
        summary = {m: {"f1": round(float(average[f"{m}_f1"]), 4), "auc": round(float(average[f"{m}_auc"]), 4),
                       "accuracy": round(float(average[f"{m}_accuracy"]), 4)} for m in [*methods_run, *tr.BLIND]}
        out.note("captures", str(Path(str(cfg.captures)).expanduser().resolve()))
        out.note("average", summary)
        by_object_average = by_object[by_object["affordance"] == "average"].iloc[0]
        out.note("average_per_object", {m: {"f1": round(float(by_object_average[f"{m}_f1"]), 4),
                                            "auc": round(float(by_object_average[f"{m}_auc"]), 4)} for m in methods_run})
        out.note("timing_seconds", {**seconds, "total": round(time.perf_counter() - started, 2), "n_jobs": int(cfg.n_jobs)})
        out.count(captures=int(n), objects=int(np.unique(objects).size), affordances=len(scored))
        log.info("transfer: %d captures of %d objects, %d affordances; mean AUC / F1: %s; always-positive F1 %.3f",
                 n, np.unique(objects).size, len(scored),
                 ", ".join(f"{mt.METHODS[m].name} {summary[m]['auc']:.3f} / {summary[m]['f1']:.3f}" for m in methods_run),
                 summary["always_positive"]["f1"])

    inputs = {"train": train, "features": real, **({"evaluate": evaluate} if evaluate is not None else {})}
    return artifacts.produce(cfg, "transfer", config=config, inputs=inputs, build=build)


main = hydra_stage("transfer", run)
