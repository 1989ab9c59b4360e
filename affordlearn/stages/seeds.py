"""``affordlearn seeds``: how much Table 1's averages move with the seed of the dataset and the splits.

``make paper-tables-seeds`` runs synth -> extract -> train -> evaluate once per extra seed, each in
its own outputs root ``<outputs_root>/seeds/<seed>/`` (so "the latest artifact" inside one seed's
run is always that seed's, and the main run's "latest" is untouched). This stage compares the main
run's seed (``seed``, from ``make paper-tables``) with ``seeds.extra``: for each it reads the latest
complete evaluate artifact whose train artifact was made with that seed, from the seed's own root
or, failing that, from ``<outputs_root>`` itself, and writes

- ``seeds.csv``: one row per seed: its evaluate key, every method's average F1 and accuracy, LMCA-R's
  share of features kept, LMCA-R's margin over each baseline, and the ablation's mean F1 per d;
  and, when the seed's root holds a transfer artifact made from that seed's training (``make
  paper-tables-seeds`` runs one when the real captures are there), its key and every method's mean
  F1 and ROC AUC on the real captures (``transfer_<method>_{f1,auc}``), so the synthetic-to-real
  table's spread over synthetic datasets is measured too;
- ``spread.{csv,md}``: per quantity the mean, sample standard deviation, minimum and maximum over seeds;
- ``figures/seed_spread.png``: the average F1 of every method and the share kept, one dot per seed,
  beside the paper's published value.
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
import pandas as pd

from affordlearn import artifacts
from affordlearn.errors import AffordlearnError
from affordlearn.evaluation.paper import METHODS, PAPER_AVERAGE, PAPER_AVERAGE_KEPT_PERCENT
from affordlearn.stages._analysis import save_figure
from affordlearn.stages._common import hydra_stage

log = logging.getLogger("affordlearn.seeds")

BASELINES = [m for m in METHODS if m != "lmca"]


def seed_root(outputs_root: str | Path, seed: int) -> Path:
    """Where ``make paper-tables-seeds`` puts one seed's pipeline."""
    return Path(outputs_root) / "seeds" / str(int(seed))


def _latest_trained(root: Path, stage: str, wanted) -> artifacts.Artifact | None:
    """The latest complete ``stage`` artifact in ``root`` whose train artifact satisfies ``wanted`` (None: none)."""
    folder = root / stage
    candidates = []
    if folder.is_dir():
        for path in folder.iterdir():
            manifest = artifacts.read_manifest(path) if path.is_dir() else None
            if manifest is None or manifest.get("purpose"):
                continue
            art = artifacts.Artifact(stage, path.name, path, manifest)
            if wanted(artifacts.upstream(root, art, "train")):
                candidates.append((float(manifest.get("timings", {}).get("finished_unix", 0.0)), art))
    return max(candidates, key=lambda c: c[0])[1] if candidates else None


def _latest_with_seed(root: Path, seed: int) -> artifacts.Artifact | None:
    return _latest_trained(root, "evaluate", lambda train: int(train.config.get("seed", -1)) == int(seed))


def evaluate_for_seed(outputs_root: str | Path, seed: int) -> tuple[artifacts.Artifact, Path]:
    """The latest complete evaluate artifact made with ``seed``: from its seed root, else the main root."""
    for root in (seed_root(outputs_root, seed), Path(outputs_root)):
        art = _latest_with_seed(root, seed)
        if art is not None:
            return art, root
    raise AffordlearnError(f"{seed_root(outputs_root, seed) / 'evaluate'}: no complete evaluate artifact for seed {seed} "
                           f"(nor in {Path(outputs_root) / 'evaluate'}); run `make paper-tables-seeds` (or "
                           f"`make paper-tables SEED={seed}`) first")


def transfer_for(root: Path, evaluate: artifacts.Artifact) -> artifacts.Artifact | None:
    """The latest complete transfer artifact in ``root`` scored with ``evaluate``'s train artifact (None: none)."""
    train_key = artifacts.upstream(root, evaluate, "train").key
    return _latest_trained(root, "transfer", lambda train: train.key == train_key)


def transfer_columns(transfer: artifacts.Artifact) -> dict:
    """Every method's mean F1 and ROC AUC over the real captures' affordances (``transfer.csv``'s average row)."""
    from affordlearn.evaluation.transfer import TRANSFER_METHODS

    table = pd.read_csv(transfer.file("transfer.csv"))
    average = table[table["affordance"] == "average"]
    if len(average) != 1:
        raise AffordlearnError(f"{transfer.path / 'transfer.csv'}: no single 'average' row")
    average = average.iloc[0]
    row: dict[str, object] = {"transfer_key": transfer.key}
    for method in TRANSFER_METHODS:
        for metric in ("f1", "auc"):
            if f"{method}_{metric}" in average.index:
                row[f"transfer_{method}_{metric}"] = float(average[f"{method}_{metric}"])
    return row


def seed_row(seed: int, evaluate: artifacts.Artifact) -> dict:
    """The averages of one seed's Table 1 (and ablation, when evaluate ran it)."""
    table = pd.read_csv(evaluate.file("table1.csv"))
    average = table[table["affordance"] == "average"]
    if len(average) != 1:
        raise AffordlearnError(f"{evaluate.path / 'table1.csv'}: no single 'average' row")
    average = average.iloc[0]
    row: dict[str, object] = {"seed": int(seed), "evaluate_key": evaluate.key}
    for method in METHODS:
        row[f"{method}_f1"] = float(average[f"{method}_f1"])
        row[f"{method}_accuracy"] = float(average[f"{method}_accuracy"])
    row["lmca_kept_percent"] = float(average["lmca_kept_percent"])
    for method in BASELINES:
        row[f"lmca_minus_{method}_f1"] = row["lmca_f1"] - row[f"{method}_f1"]
    finite = {m: row[f"{m}_f1"] for m in METHODS if np.isfinite(row[f"{m}_f1"])}
    row["lmca_best"] = bool(finite) and max(finite, key=finite.get) == "lmca"
    ablation = evaluate.path / "ablation.csv"
    if ablation.is_file():
        for _, r in pd.read_csv(ablation).iterrows():
            row[f"ablation_d{int(r['d'])}_f1"] = float(r["mean_f1"])
    return row


def transfer_spread_text(seeds: artifacts.Artifact) -> str:
    """A sentence saying what the spread's ``transfer_*`` rows are ("" when it has none)."""
    if "transfer_key" not in pd.read_csv(seeds.file("seeds.csv"), nrows=0).columns:
        return ""
    return (" The `transfer_<method>_{f1,auc}` rows are the synthetic-to-real table's mean F1 and ROC AUC on the "
            "real captures, each seed's synthetic training scored on the same real folder.")


def spread_frame(per_seed: pd.DataFrame) -> pd.DataFrame:
    """Mean, sample standard deviation, min and max over seeds of every numeric quantity."""
    rows = []
    for column in per_seed.columns:
        if column in ("seed", "evaluate_key", "transfer_key", "lmca_best"):
            continue
        values = pd.to_numeric(per_seed[column], errors="coerce").dropna().to_numpy(float)
        rows.append({"quantity": column, "n_seeds": len(values),
                     "mean": float(values.mean()) if len(values) else np.nan,
                     "std": float(values.std(ddof=1)) if len(values) > 1 else np.nan,
                     "min": float(values.min()) if len(values) else np.nan,
                     "max": float(values.max()) if len(values) else np.nan})
    rows.append({"quantity": "lmca_best_share", "n_seeds": len(per_seed),
                 "mean": float(per_seed["lmca_best"].astype(bool).mean()), "std": np.nan, "min": np.nan, "max": np.nan})
    return pd.DataFrame(rows)


def spread_markdown(spread: pd.DataFrame, per_seed: pd.DataFrame) -> str:
    paper = {f"{m}_f1": PAPER_AVERAGE[m][0] for m in METHODS}
    paper["lmca_kept_percent"] = float(PAPER_AVERAGE_KEPT_PERCENT)
    seeds = ", ".join(str(s) for s in per_seed["seed"])
    lines = [f"| quantity | mean \u00b1 sd over seeds ({seeds}) | min - max | paper |", "|:--|--:|--:|--:|"]
    for _, r in spread.iterrows():
        if r["quantity"] == "lmca_best_share":
            lines.append(f"| LMCA-R has the best average F1 | {int(round(r['mean'] * r['n_seeds']))} of "
                         f"{int(r['n_seeds'])} seeds | | yes |")
            continue
        digits = 1 if "percent" in r["quantity"] or "accuracy" in r["quantity"] else 3
        sd = f" \u00b1 {r['std']:.{digits}f}" if np.isfinite(r["std"]) else ""
        ref = paper.get(r["quantity"])
        lines.append(f"| {r['quantity']} | {r['mean']:.{digits}f}{sd} | {r['min']:.{digits}f} - {r['max']:.{digits}f} | "
                     f"{'' if ref is None else (f'{ref:.0f}' if digits == 1 else f'{ref:.2f}')} |")
    return "\n".join(lines) + "\n"


def spread_figure(per_seed: pd.DataFrame):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9, 3.6), dpi=100)
    fig.subplots_adjust(left=0.08, right=0.98, top=0.86, bottom=0.16, wspace=0.35)
    ax, ax_kept = fig.add_subplot(1, 3, (1, 2)), fig.add_subplot(1, 3, 3)
    rng = np.random.default_rng(0)  # horizontal jitter of the dots only
    for x, method in enumerate(METHODS):
        values = per_seed[f"{method}_f1"].to_numpy(float)
        values = values[np.isfinite(values)]
        if len(values):
            ax.scatter(x + rng.uniform(-0.08, 0.08, len(values)), values, s=22, color="#3b6ea8", zorder=3)
            if len(values) > 1:
                ax.errorbar(x + 0.22, values.mean(), yerr=values.std(ddof=1), fmt="s", color="#222", capsize=4)
        ax.scatter(x - 0.25, PAPER_AVERAGE[method][0], marker="*", s=90, color="#c0392b", zorder=3,
                   label="paper" if x == 0 else None)
    ax.set_xticks(range(len(METHODS)), list(METHODS.values()))
    ax.set_ylabel("average F1 over affordances")
    ax.set_title(f"Table 1 average F1, {len(per_seed)} seeds (dots), mean \u00b1 sd (square)", fontsize=9)
    ax.legend(fontsize=8, loc="lower right")
    kept = per_seed["lmca_kept_percent"].to_numpy(float)
    ax_kept.scatter(rng.uniform(-0.08, 0.08, len(kept)), kept, s=22, color="#3b6ea8", zorder=3)
    ax_kept.axhline(PAPER_AVERAGE_KEPT_PERCENT, color="#c0392b", ls="--", lw=1, label="paper 37 %")
    ax_kept.set_xticks([0], ["LMCA-R"])
    ax_kept.set_xlim(-0.5, 0.5)
    ax_kept.set_ylabel("% of features kept")
    ax_kept.set_title("share of features kept", fontsize=9)
    ax_kept.legend(fontsize=8)
    return fig


def run(cfg) -> artifacts.Artifact:
    outputs_root = cfg.get("outputs_root", "outputs")
    seeds = [int(cfg.seed)] + [int(s) for s in cfg.seeds.extra]
    if len(set(seeds)) != len(seeds) or len(seeds) < 2:
        raise AffordlearnError(f"seeds.extra={list(cfg.seeds.extra)}: give at least one seed other than seed={int(cfg.seed)}, "
                               "each once")
    found = {s: evaluate_for_seed(outputs_root, s) for s in seeds}
    evaluations = {s: art for s, (art, _) in found.items()}
    transfers = {s: t for s, (art, root) in found.items() if (t := transfer_for(root, art)) is not None}
    if transfers and len(transfers) < len(seeds):
        log.info("seeds: transfer artifacts for seeds %s only; the transfer spread is over those",
                 ", ".join(str(s) for s in transfers))

    def build(out: artifacts.Staging) -> None:
        per_seed = pd.DataFrame([{**seed_row(s, evaluations[s]),
                                  **(transfer_columns(transfers[s]) if s in transfers else {})} for s in seeds])
        per_seed.to_csv(out.dir / "seeds.csv", index=False, float_format="%.6g")
        spread = spread_frame(per_seed)
        spread.to_csv(out.dir / "spread.csv", index=False, float_format="%.6g")
        (out.dir / "spread.md").write_text(spread_markdown(spread, per_seed))
        save_figure(spread_figure(per_seed), out.dir / "figures" / "seed_spread", ["png"], dpi=int(cfg.seeds.dpi))
        out.count(seeds=len(seeds))
        timings = {}
        for s, art in evaluations.items():
            chain = [art]
            for stage in ("train", "features", "segment", "ingest", "synth"):
                try:
                    chain.append(artifacts.upstream(found[s][1], art, stage))
                except AffordlearnError:
                    pass
            timings[str(s)] = round(sum(float(a.manifest.get("timings", {}).get("seconds", 0.0)) for a in chain), 1)
        out.note("stage_seconds_per_seed", timings)
        out.note("roots", {str(s): str(root) for s, (_, root) in found.items()})

    inputs = {f"evaluate_seed{s}": art for s, art in evaluations.items()}
    inputs.update({f"transfer_seed{s}": art for s, art in transfers.items()})
    return artifacts.produce(cfg, "seeds", config={"seeds": seeds}, inputs=inputs, build=build)


main = hydra_stage("seeds", run)
