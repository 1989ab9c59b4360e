"""The seed sweep's tables and figure (``affordlearn seeds``; the report and ``readme-tables`` say
what its transfer rows are): one row per seed from its Table 1 (and ablation, and transfer when
there is one), the spread over seeds, and the dots-per-seed figure.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from affordlearn import artifacts, files
from affordlearn.errors import AffordlearnError
from affordlearn.evaluation.paper import METHODS, PAPER_AVERAGE, PAPER_AVERAGE_KEPT_PERCENT

BASELINES = [m for m in METHODS if m != "lmca"]


def _average_row(artifact: artifacts.Artifact, table: str) -> pd.Series:
    """The one ``average`` row of a table of ``artifact`` (Table 1, the transfer table)."""
    frame = files.read_table(artifact, table)
    average = frame[frame["affordance"] == "average"]
    if len(average) != 1:
        raise AffordlearnError(f"{artifact.path / table}: no single 'average' row")
    return average.iloc[0]


def transfer_columns(transfer: artifacts.Artifact) -> dict:
    """Every method's mean F1 and ROC AUC over the real captures' affordances (``transfer.csv``'s average row)."""
    from affordlearn.evaluation.transfer import TRANSFER_METHODS

    average = _average_row(transfer, "transfer.csv")
    row: dict[str, object] = {"transfer_key": transfer.key}
    for method in TRANSFER_METHODS:
        for metric in ("f1", "auc"):
            if f"{method}_{metric}" in average.index:
                row[f"transfer_{method}_{metric}"] = float(average[f"{method}_{metric}"])
    return row


def seed_row(seed: int, evaluate: artifacts.Artifact) -> dict:
    """The averages of one seed's Table 1 (and ablation, when evaluate ran it)."""
    average = _average_row(evaluate, "table1.csv")
    row: dict[str, object] = {"seed": int(seed), "evaluate_key": evaluate.key}
    for method in METHODS:
        row[f"{method}_f1"] = float(average[f"{method}_f1"])
        row[f"{method}_accuracy"] = float(average[f"{method}_accuracy"])
    row["lmca_kept_percent"] = float(average["lmca_kept_percent"])
    for method in BASELINES:
        row[f"lmca_minus_{method}_f1"] = row["lmca_f1"] - row[f"{method}_f1"]
    finite = {m: row[f"{m}_f1"] for m in METHODS if np.isfinite(row[f"{m}_f1"])}
    row["lmca_best"] = bool(finite) and max(finite, key=finite.get) == "lmca"
    ablation = files.read_table(evaluate, "ablation.csv", optional=True)
    if ablation is not None:
        for _, r in ablation.iterrows():
            row[f"ablation_d{int(r['d'])}_f1"] = float(r["mean_f1"])
    return row


def transfer_spread_text(seeds: artifacts.Artifact) -> str:
    """A sentence saying what the spread's ``transfer_*`` rows are ("" when it has none)."""
    if "transfer_key" not in files.read_table(seeds, "seeds.csv", nrows=0).columns:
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
