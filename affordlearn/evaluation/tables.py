"""Table 1 (per-affordance classification), the comparison with the paper, and the d ablation.

Tables are built as pandas frames of plain numbers (written as CSV) and rendered to Markdown and
LaTeX from one list of cells, so the three formats cannot disagree. A cell knows whether it is
bold (the best F1 of its row, compared at the printed precision so printed ties are all bold,
as in the paper).

Every mean carries its standard error over the splits, corrected for their overlap (Nadeau and
Bengio 2003, see :mod:`affordlearn.evaluation.significance`); each baseline's cell is marked when
LMCA-R is significantly better (``↓``: the baseline is below) or worse (``↑``) on that affordance
by the corrected resampled t-test, and on the average row by the Wilcoxon signed-rank test over
affordances.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from affordlearn.evaluation import significance
from affordlearn.evaluation.methods import names
from affordlearn.evaluation.paper import METHODS, PAPER_AVERAGE, PAPER_AVERAGE_KEPT_PERCENT
from affordlearn.text import display_name, latex_escape

OK = "ok"
NO_POSITIVES = "no positives"
REFERENCE = "lmca"  # the method every other is tested against
#: marks of a baseline cell: LMCA-R significantly better (the baseline is below) or worse
LMCA_BETTER, LMCA_WORSE = "lmca_better", "lmca_worse"
MARK_TEXT = {LMCA_BETTER: ("\u2193", "$\\downarrow$"), LMCA_WORSE: ("\u2191", "$\\uparrow$")}


@dataclass(frozen=True)
class Cell:
    text: str
    bold: bool = False
    mark: str = ""  # LMCA_BETTER / LMCA_WORSE / "": drawn after the text (an arrow)


def _mean_or_nan(values: pd.Series) -> float:
    values = values.dropna()
    return float(values.mean()) if len(values) else float("nan")


def mark_of(result: significance.TestResult, alpha: float) -> str:
    """The mark of a baseline cell from the test of LMCA-R minus that baseline."""
    if not result.significant(alpha):
        return ""
    return LMCA_BETTER if result.mean_difference > 0 else LMCA_WORSE


def _by_split(frame: pd.DataFrame, column: str) -> pd.Series:
    return frame.set_index("split")[column].sort_index()


def table1_frame(
    per_split: pd.DataFrame,
    counts: dict[str, tuple[int, int]],
    affordance_status: dict[str, str],
    method_status: dict[str, str],
    test_train_ratio: dict[str, float],
    alpha: float,
) -> pd.DataFrame:
    """Mean test scores over splits per affordance and method, with standard errors and paired tests,
    plus an ``average`` row.

    Parameters
    ----------
    per_split : DataFrame
        One row per (affordance, split, method) with columns f1, accuracy, precision, recall and
        (LMCA-R) frac_nonzero, for the splits that trained.
    counts : affordance -> (positives, negatives) over the whole dataset, in table order.
    affordance_status : affordance -> "ok", "no positives" or "not trainable: N positives".
    method_status : method -> "ok" or why it did not run (e.g. "not run: no CNN model").
    test_train_ratio : affordance -> n_test / n_train of its splits (Nadeau-Bengio correction).
    alpha : significance level of the marks.

    Returns
    -------
    DataFrame with one row per affordance then ``average`` (mean over the "ok" affordances):
    affordance, positives, negatives, status, n_splits, <method>_f1, <method>_f1_se (corrected
    standard error), <method>_f1_se_plain (s / sqrt(J)), <method>_accuracy (percent),
    <method>_accuracy_se, <method>_f1_std, lmca_kept_percent, lmca_kept_percent_se and, per
    baseline, <method>_lmca_minus_f1, <method>_vs_lmca_p and <method>_vs_lmca_mark. Per
    affordance the p-value is the corrected resampled t-test over the splits; on the average
    row it is the Wilcoxon signed-rank test over the affordances' mean F1. The average row's
    standard errors are those of the per-split means over affordances (split k of every
    affordance taken together).
    """
    rows = []
    ok_frames = []
    for affordance, (n_pos, n_neg) in counts.items():
        status = affordance_status.get(affordance, OK)
        row: dict[str, object] = {"affordance": affordance, "positives": n_pos, "negatives": n_neg, "status": status}
        sub = per_split[per_split["affordance"] == affordance] if status == OK else per_split.iloc[0:0]
        row["n_splits"] = int(sub["split"].nunique()) if len(sub) else 0
        ratio = float(test_train_ratio.get(affordance, np.nan)) if len(sub) else np.nan
        if len(sub) and not np.isfinite(ratio):
            raise ValueError(f"no n_test/n_train ratio for affordance '{affordance}'")
        row["test_train_ratio"] = ratio
        for method in METHODS:
            m = sub[sub["method"] == method] if method_status.get(method, OK) == OK else sub.iloc[0:0]
            row[f"{method}_f1"] = _mean_or_nan(m["f1"]) if len(m) else float("nan")
            row[f"{method}_f1_se"] = significance.corrected_standard_error(m["f1"], ratio) if len(m) else float("nan")
            row[f"{method}_f1_se_plain"] = significance.standard_error(m["f1"]) if len(m) else float("nan")
            row[f"{method}_accuracy"] = 100.0 * _mean_or_nan(m["accuracy"]) if len(m) else float("nan")
            row[f"{method}_accuracy_se"] = (100.0 * significance.corrected_standard_error(m["accuracy"], ratio)
                                            if len(m) else float("nan"))
            row[f"{method}_f1_std"] = float(m["f1"].std(ddof=0)) if len(m) else float("nan")
        lm = sub[sub["method"] == REFERENCE]
        row["lmca_kept_percent"] = 100.0 * _mean_or_nan(lm["frac_nonzero"]) if len(lm) else float("nan")
        row["lmca_kept_percent_se"] = (100.0 * significance.corrected_standard_error(lm["frac_nonzero"], ratio)
                                       if len(lm) else float("nan"))
        for method in METHODS:
            if method == REFERENCE:
                continue
            m = sub[sub["method"] == method] if method_status.get(method, OK) == OK else sub.iloc[0:0]
            if len(m) and len(lm):
                ref, other = _by_split(lm, "f1").align(_by_split(m, "f1"), join="inner")
                result = significance.corrected_resampled_ttest(ref.to_numpy(), other.to_numpy(), ratio)
            else:
                result = significance.TestResult(float("nan"), float("nan"), float("nan"), float("nan"), 0)
            row[f"{method}_lmca_minus_f1"] = result.mean_difference
            row[f"{method}_vs_lmca_p"] = result.p_value
            row[f"{method}_vs_lmca_mark"] = mark_of(result, alpha)
        rows.append(row)
        if status == OK and len(sub):
            ok_frames.append(sub)
    table = pd.DataFrame(rows)
    ok = table[table["status"] == OK]
    average: dict[str, object] = {
        "affordance": "average",
        "positives": None,
        "negatives": None,
        "status": OK if len(ok) else "no trainable affordance",
        "n_splits": int(ok["n_splits"].sum()) if len(ok) else 0,
    }
    for column in table.columns:
        if column not in average and not column.endswith("_mark"):
            values = ok[column] if len(ok) else pd.Series(dtype=float)
            average[column] = float(values.mean()) if values.notna().any() else float("nan")
    ratio = float(average.get("test_train_ratio", np.nan))
    pooled = pd.concat(ok_frames, ignore_index=True) if ok_frames else per_split.iloc[0:0]
    for method in METHODS:
        m = pooled[pooled["method"] == method] if method_status.get(method, OK) == OK else pooled.iloc[0:0]
        split_means = m.groupby("split")[["f1", "accuracy"]].mean() if len(m) else pd.DataFrame(columns=["f1", "accuracy"])
        average[f"{method}_f1_se"] = significance.corrected_standard_error(split_means["f1"], ratio) if len(m) else float("nan")
        average[f"{method}_f1_se_plain"] = significance.standard_error(split_means["f1"]) if len(m) else float("nan")
        average[f"{method}_accuracy_se"] = (100.0 * significance.corrected_standard_error(split_means["accuracy"], ratio)
                                            if len(m) else float("nan"))
        if method == REFERENCE:
            kept = m.groupby("split")["frac_nonzero"].mean() if len(m) else pd.Series(dtype=float)
            average["lmca_kept_percent_se"] = 100.0 * significance.corrected_standard_error(kept, ratio) if len(m) else float("nan")
            continue
        if method_status.get(method, OK) == OK and len(ok):
            result = significance.wilcoxon_signed_rank(ok[f"{REFERENCE}_f1"].to_numpy(), ok[f"{method}_f1"].to_numpy())
        else:
            result = significance.TestResult(float("nan"), float("nan"), float("nan"), float("nan"), 0)
        average[f"{method}_lmca_minus_f1"] = result.mean_difference
        average[f"{method}_vs_lmca_p"] = result.p_value
        average[f"{method}_vs_lmca_mark"] = mark_of(result, alpha)
    return pd.concat([table, pd.DataFrame([average])], ignore_index=True)


def best_methods(row: pd.Series, methods: list[str]) -> set[str]:
    printed = {m: round(float(row[f"{m}_f1"]), 2) for m in methods if np.isfinite(row[f"{m}_f1"])}
    if not printed:
        return set()
    top = max(printed.values())
    return {m for m, v in printed.items() if v == top}


def _se_text(se: float) -> str:
    return f"{se:.2f}" if np.isfinite(se) else "?"


def table1_cells(table: pd.DataFrame, method_status: dict[str, str]) -> tuple[list[str], list[list[Cell]]]:
    """Header and cells of Table 1: "F1\u00b1SE (accuracy %)" per method, LMCA-R with its % kept,
    baselines marked where LMCA-R is significantly better or worse."""
    header = ["Affordance (pos, neg)"] + list(METHODS.values())
    ran = [m for m in METHODS if method_status.get(m, OK) == OK]
    body = []
    for _, row in table.iterrows():
        is_average = row["affordance"] == "average"
        name = "Average" if is_average else f"{display_name(row['affordance'])} ({row['positives']}, {row['negatives']})"
        cells = [Cell(name, bold=is_average)]
        if row["status"] != OK:
            cells += [Cell(str(row["status"]))] + [Cell("") for _ in range(len(METHODS) - 1)]
            body.append(cells)
            continue
        best = best_methods(row, ran)
        acc_digits = 2 if is_average else 1
        for method in METHODS:
            status = method_status.get(method, OK)
            if status != OK:
                cells.append(Cell(status if is_average else "not run"))
                continue
            f1, acc = row[f"{method}_f1"], row[f"{method}_accuracy"]
            text = f"{f1:.2f}\u00b1{_se_text(row[f'{method}_f1_se'])} ({acc:.{acc_digits}f})"
            if method == REFERENCE:
                text += f" {row['lmca_kept_percent']:.0f}%"
            mark = row.get(f"{method}_vs_lmca_mark", "")
            cells.append(Cell(text, bold=method in best, mark=mark if isinstance(mark, str) else ""))
        body.append(cells)
    return header, body


def paper_comparison_frame(table: pd.DataFrame, method_status: dict[str, str]) -> pd.DataFrame:
    """Our Table 1 averages beside the paper's published averages, one row per method."""
    average = table[table["affordance"] == "average"].iloc[0]
    n_ok = int(((table["status"] == OK) & (table["affordance"] != "average")).sum())
    rows = []
    for method, name in METHODS.items():
        ran = method_status.get(method, OK) == OK
        paper_f1, paper_acc = PAPER_AVERAGE[method]
        ours_f1 = float(average[f"{method}_f1"]) if ran else float("nan")
        ours_acc = float(average[f"{method}_accuracy"]) if ran else float("nan")
        rows.append({
            "method": name,
            "status": method_status.get(method, OK),
            "ours_f1": ours_f1,
            "ours_f1_se": float(average[f"{method}_f1_se"]) if ran else float("nan"),
            "ours_accuracy": ours_acc,
            "paper_f1": paper_f1,
            "paper_accuracy": paper_acc,
            "delta_f1": ours_f1 - paper_f1,
            "ours_kept_percent": float(average["lmca_kept_percent"]) if method == "lmca" else float("nan"),
            "paper_kept_percent": float(PAPER_AVERAGE_KEPT_PERCENT) if method == "lmca" else float("nan"),
            "n_affordances": n_ok,
        })
    return pd.DataFrame(rows)


def paper_comparison_cells(frame: pd.DataFrame) -> tuple[list[str], list[list[Cell]]]:
    header = ["Method", "ours F1\u00b1SE (acc %)", "paper F1 (acc %)", "F1 ours - paper", "% features kept (ours / paper)"]
    body = []
    for _, row in frame.iterrows():
        if row["status"] != OK:
            ours, delta = str(row["status"]), ""
        else:
            ours = f"{row['ours_f1']:.2f}\u00b1{_se_text(row['ours_f1_se'])} ({row['ours_accuracy']:.2f})"
            delta = f"{row['delta_f1']:+.2f}"
        kept = (
            f"{row['ours_kept_percent']:.0f}% / {row['paper_kept_percent']:.0f}%"
            if np.isfinite(row["paper_kept_percent"]) else ""
        )
        body.append([Cell(row["method"]), Cell(ours), Cell(f"{row['paper_f1']:.2f} ({row['paper_accuracy']:.2f})"),
                     Cell(delta), Cell(kept)])
    return header, body


def ablation_frame(per_split: pd.DataFrame, test_train_ratio: dict[str, float], alpha: float,
                   reference_d: int = 3) -> pd.DataFrame:
    """Mean LMCA-R test scores per projection dimension d over all (affordance, split) pairs, each d
    tested against ``reference_d`` (the paper's d = 3).

    ``per_split`` has columns affordance, split, d, f1, accuracy, frac_nonzero. Means are taken
    per affordance first, then over affordances (as Table 1's average row); ``mean_f1_se`` is the
    corrected standard error of the per-split means over affordances. Against ``reference_d``:
    ``p_vs_d3`` is the Wilcoxon signed-rank test over the affordances' mean F1, ``n_better_than_d3``
    and ``n_worse_than_d3`` count affordances whose corrected resampled t-test over the splits is
    significant at ``alpha`` in that direction.
    """
    per_aff = per_split.groupby(["d", "affordance"], sort=True)[["f1", "accuracy", "frac_nonzero"]].mean()
    by_d = per_aff.groupby(level="d").agg(["mean"])
    by_d.columns = [c[0] for c in by_d.columns]
    by_d = by_d.reset_index().rename(columns={"f1": "mean_f1", "accuracy": "mean_accuracy",
                                              "frac_nonzero": "mean_frac_nonzero"})
    by_d["mean_accuracy"] *= 100.0
    by_d["mean_kept_percent"] = 100.0 * by_d.pop("mean_frac_nonzero")
    by_d["n_affordances"] = per_split.groupby("d")["affordance"].nunique().to_numpy()
    ratios = [float(test_train_ratio[a]) for a in sorted(per_split["affordance"].unique())]
    ratio = float(np.mean(ratios)) if ratios else float("nan")
    split_means = per_split.groupby(["d", "split"])[["f1", "frac_nonzero"]].mean()
    by_d["mean_f1_se"] = [significance.corrected_standard_error(split_means.loc[d, "f1"], ratio) for d in by_d["d"]]
    by_d["mean_kept_percent_se"] = [100.0 * significance.corrected_standard_error(split_means.loc[d, "frac_nonzero"], ratio)
                                    for d in by_d["d"]]
    reference = by_d.loc[by_d["d"] == reference_d, "mean_f1"]
    by_d["delta_f1_vs_d3"] = by_d["mean_f1"] - (float(reference.iloc[0]) if len(reference) else np.nan)
    p_values, better, worse = [], [], []
    ref_aff = per_aff.loc[reference_d]["f1"] if reference_d in per_aff.index.get_level_values("d") else None
    for d in by_d["d"]:
        if ref_aff is None or d == reference_d:
            p_values.append(float("nan"))
            better.append(0)
            worse.append(0)
            continue
        here, ref = per_aff.loc[d]["f1"].align(ref_aff, join="inner")
        p_values.append(significance.wilcoxon_signed_rank(here.to_numpy(), ref.to_numpy()).p_value)
        n_better = n_worse = 0
        for affordance in here.index:
            a = per_split[(per_split["d"] == d) & (per_split["affordance"] == affordance)]
            b = per_split[(per_split["d"] == reference_d) & (per_split["affordance"] == affordance)]
            x, y = _by_split(a, "f1").align(_by_split(b, "f1"), join="inner")
            result = significance.corrected_resampled_ttest(x.to_numpy(), y.to_numpy(), float(test_train_ratio[affordance]))
            if result.significant(alpha):
                n_better += result.mean_difference > 0
                n_worse += result.mean_difference < 0
        better.append(int(n_better))
        worse.append(int(n_worse))
    by_d["p_vs_d3"] = p_values
    by_d["n_better_than_d3"] = better
    by_d["n_worse_than_d3"] = worse
    return by_d


def ablation_cells(frame: pd.DataFrame) -> tuple[list[str], list[list[Cell]]]:
    header = ["d", "mean F1 \u00b1 SE", "mean accuracy %", "% features kept", "F1 - F1(d=3)",
              "Wilcoxon p vs d=3", "affordances better / worse than d=3"]
    best = round(float(frame["mean_f1"].max()), 2) if len(frame) else None
    body = []
    for _, row in frame.iterrows():
        delta = row["delta_f1_vs_d3"]
        p = row["p_vs_d3"]
        body.append([
            Cell(str(int(row["d"]))),
            Cell(f"{row['mean_f1']:.3f}\u00b1{row['mean_f1_se']:.3f}", bold=round(float(row["mean_f1"]), 2) == best),
            Cell(f"{row['mean_accuracy']:.2f}"),
            Cell(f"{row['mean_kept_percent']:.0f}%"),
            Cell(f"{delta:+.3f}" if np.isfinite(delta) else ""),
            Cell(f"{p:.3f}" if np.isfinite(p) else ""),
            Cell("" if int(row["d"]) == 3 else f"{int(row['n_better_than_d3'])} / {int(row['n_worse_than_d3'])}"),
        ])
    return header, body


def with_average_row(table: pd.DataFrame, n_blank: int) -> pd.DataFrame:
    """``table`` and an ``average`` row: its first column "average", the next ``n_blank`` empty, every
    later column its mean over the rows (NaN where a row is)."""
    if not len(table):
        return table
    columns = list(table.columns)
    average = {columns[0]: "average", **dict.fromkeys(columns[1:1 + n_blank], np.nan),
               **{c: float(table[c].mean(skipna=False)) for c in columns[1 + n_blank:]}}
    return pd.concat([table, pd.DataFrame([average])], ignore_index=True)


def method_cells(table: pd.DataFrame, methods, first: str, name_of, cell_of,
                 column: str = "f1") -> tuple[list[str], list[list[Cell]]]:
    """Header ``first`` then each method's display name; a row per row of ``table``: ``name_of(row)``,
    then per method ``cell_of(row, method)``, or "n/a" where ``row[f"{method}_{column}"]`` is not finite."""
    header = [first, *names(methods).values()]
    body = [[Cell(name_of(row))] + [cell_of(row, m) if np.isfinite(row[f"{m}_{column}"]) else Cell("n/a")
                                    for m in methods] for _, row in table.iterrows()]
    return header, body


def render_markdown(header: list[str], body: list[list[Cell]]) -> str:
    """A GitHub-flavoured Markdown table; bold cells as ``**text**``."""

    def fmt(cell: Cell) -> str:
        text = cell.text.replace("|", "\\|")
        text = f"**{text}**" if cell.bold and text else text
        return f"{text} {MARK_TEXT[cell.mark][0]}" if cell.mark else text

    lines = ["| " + " | ".join(header) + " |", "|" + "|".join(["---"] * len(header)) + "|"]
    lines += ["| " + " | ".join(fmt(c) for c in row) + " |" for row in body]
    return "\n".join(lines) + "\n"


def _latex(text: str) -> str:
    """LaTeX-escaped text with the standard errors' plus-minus sign as math."""
    return latex_escape(text).replace("\u00b1", r"$\pm$")


def render_latex(header: list[str], body: list[list[Cell]], caption: str, label: str) -> str:
    """A ``table`` environment (booktabs rules); bold cells as ``\\textbf``; a status row spans
    the method columns when only its first method cell is filled."""

    def fmt(cell: Cell) -> str:
        text = _latex(cell.text)
        text = f"\\textbf{{{text}}}" if cell.bold and text else text
        return f"{text} {MARK_TEXT[cell.mark][1]}" if cell.mark else text

    n = len(header)
    lines = [
        "\\begin{table}[ht]",
        "\\centering",
        f"\\begin{{tabular}}{{l{'l' * (n - 1)}}}",
        "\\toprule",
        " & ".join(f"\\textbf{{{_latex(h)}}}" for h in header) + " \\\\",
        "\\midrule",
    ]
    for row in body:
        if n > 2 and row[1].text and all(not c.text for c in row[2:]):
            lines.append(f"{fmt(row[0])} & \\multicolumn{{{n - 1}}}{{l}}{{{fmt(row[1])}}} \\\\")
        else:
            lines.append(" & ".join(fmt(c) for c in row) + " \\\\")
    lines += ["\\bottomrule", "\\end{tabular}", f"\\caption{{{latex_escape(caption)}}}", f"\\label{{{label}}}",
              "\\end{table}"]
    return "\n".join(lines) + "\n"


def write_table(folder: Path, stem: str, frame: pd.DataFrame, cells: tuple[list[str], list[list[Cell]]],
                latex: tuple[str, str] | None = None) -> None:
    """``<stem>.csv`` (the numbers, at ``%.6g``), ``<stem>.md`` and, with ``latex`` (caption, label),
    ``<stem>.tex``: every table of the analysis stages, written one way."""
    frame.to_csv(Path(folder) / f"{stem}.csv", index=False, float_format="%.6g")
    (Path(folder) / f"{stem}.md").write_text(render_markdown(*cells))
    if latex is not None:
        (Path(folder) / f"{stem}.tex").write_text(render_latex(*cells, *latex))
