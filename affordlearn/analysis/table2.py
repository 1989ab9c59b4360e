"""Table 2: the nearest affordances of each affordance, as CSV rows, Markdown and LaTeX."""

from __future__ import annotations

import pandas as pd

from affordlearn.analysis.association import PAPER_TABLE2
from affordlearn.text import display_name, latex_escape


def table2_frame(names: list[str], nearest: list[list[tuple[str, float]]]) -> pd.DataFrame:
    """One row per affordance: its k nearest (name, KL), the paper's three, and how many agree."""
    rows = []
    for name, neighbours in zip(names, nearest):
        row = {"affordance": name}
        for rank, (other, kl) in enumerate(neighbours, start=1):
            row[f"nearest_{rank}"] = other
            row[f"kl_{rank}"] = kl
        paper = PAPER_TABLE2.get(name)
        for rank in range(1, 4):
            row[f"paper_{rank}"] = paper[rank - 1] if paper else ""
        row["shared_with_paper"] = len({o for o, _ in neighbours[:3]} & set(paper)) if paper else pd.NA
        rows.append(row)
    return pd.DataFrame(rows)


def _nearest_columns(frame: pd.DataFrame) -> list[str]:
    return [c for c in frame.columns if c.startswith("nearest_")]


def table2_markdown(frame: pd.DataFrame) -> str:
    """The paper's layout: Affordance | 1. | 2. | 3., each cell "Name (KL)"."""
    columns = _nearest_columns(frame)
    header = "| Affordance | " + " | ".join(f"{i}." for i in range(1, len(columns) + 1)) + " |"
    lines = [header, "|:--" * (len(columns) + 1) + "|"]
    for _, row in frame.iterrows():
        cells = [f"{display_name(row[c])} ({row[c.replace('nearest', 'kl')]:.3g})" for c in columns]
        lines.append(f"| **{display_name(row['affordance'])}** | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def table2_latex(frame: pd.DataFrame) -> str:
    """A ``tabular`` like the paper's Table 2 (names only; the KL values are in the CSV)."""
    columns = _nearest_columns(frame)
    lines = [
        r"\begin{tabular}{l" + " l" * len(columns) + "}",
        r"\textbf{Affordance} & " + " & ".join(rf"\textbf{{{i}.}}" for i in range(1, len(columns) + 1)) + r" \\ \hline",
    ]
    for _, row in frame.iterrows():
        cells = [latex_escape(display_name(row[c])) for c in columns]
        lines.append(rf"\textbf{{{latex_escape(display_name(row['affordance']))}}} & " + " & ".join(cells) + r" \\")
    lines += [r"\hline", r"\end{tabular}"]
    return "\n".join(lines) + "\n"


def comparison_markdown(frame: pd.DataFrame) -> str:
    """Ours next to the paper's three nearest, with the number they share."""
    columns = _nearest_columns(frame)[:3]
    lines = ["| Affordance | ours (1, 2, 3) | paper (1, 2, 3) | shared |", "|:--|:--|:--|--:|"]
    for _, row in frame.iterrows():
        ours = ", ".join(display_name(row[c]) for c in columns)
        paper_names = [row[f"paper_{i}"] for i in range(1, 4) if row[f"paper_{i}"]]
        paper = ", ".join(display_name(p) for p in paper_names) if paper_names else "(not in the paper)"
        shared = "" if pd.isna(row["shared_with_paper"]) else str(int(row["shared_with_paper"]))
        lines.append(f"| {display_name(row['affordance'])} | {ours} | {paper} | {shared} |")
    return "\n".join(lines) + "\n"


def shared_by_chance(frame: pd.DataFrame, k: int = 3) -> float:
    """Expected number of neighbours shared with the paper if ours were ``k`` random others.

    For row ``a`` with ``m_a`` of the paper's neighbours among the other ``n - 1`` affordances,
    ``k`` random picks share ``k * m_a / (n - 1)`` on average; summed over rows.
    """
    names = set(frame["affordance"])
    n = len(names)
    if n < 2:
        return 0.0
    total = 0.0
    for name in frame["affordance"]:
        paper = set(PAPER_TABLE2.get(name, ())) & (names - {name})
        total += min(k, n - 1) * len(paper) / (n - 1)
    return total
