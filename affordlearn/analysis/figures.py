"""Matplotlib figures of the analysis stages, built on ``Figure`` objects (no pyplot state).

Every function returns a :class:`matplotlib.figure.Figure`; saving (with fixed metadata so reruns
are byte-identical) is the stage's business.
"""

from __future__ import annotations

import numpy as np
from matplotlib import patheffects
from matplotlib.cm import ScalarMappable
from matplotlib.colors import LinearSegmentedColormap, LogNorm
from matplotlib.figure import Figure

from affordlearn.text import display_name

#: The feature-projection colour map: blue (0) to red (1), linear in RGB like the renderer.
BLUE_RED = LinearSegmentedColormap.from_list("blue_red", [(0.0, 0.0, 1.0), (1.0, 0.0, 0.0)])

SUM_COLOUR = "#3b6ea8"
KL_COLOUR = "#e08a2c"


def selection_barplot(affordance: str, group_names: list[str], sums: np.ndarray, kls: np.ndarray, n_splits: int | None = None) -> Figure:
    """The paper's Fig. 3-4: per group the share of the weight (left axis) and KL to uniform (right).

    Parameters
    ----------
    affordance : str
    group_names : list of str
    sums : ndarray (n_groups,)
        Sum of the normalised weights in each group (adds up to 1).
    kls : ndarray (n_groups,)
        KL(within-group normalised weights || uniform) in nats; NaN for an all-zero group.
    """
    sums = np.asarray(sums, dtype=float)
    kls = np.asarray(kls, dtype=float)
    x = np.arange(len(group_names))
    width = 0.4
    # Fixed margins instead of a layout engine: one barplot per affordance, and constrained
    # layout would nearly double the time to draw each.
    fig = Figure(figsize=(10, 4.6), dpi=100)
    fig.subplots_adjust(left=0.07, right=0.92, top=0.91, bottom=0.27)
    ax = fig.add_subplot()
    bars_sum = ax.bar(x - width / 2, sums, width, color=SUM_COLOUR, label="share of $\\|L\\|_1$ (left)")
    ax.set_ylabel("sum of normalised magnitudes")
    ax.set_ylim(0, max(float(np.nanmax(sums)) * 1.15, 1e-3))
    ax2 = ax.twinx()
    finite = np.isfinite(kls)
    bars_kl = ax2.bar(x[finite] + width / 2, kls[finite], width, color=KL_COLOUR, label="KL to uniform (right)")
    for xi in x[~finite]:
        ax2.annotate("n/a", (xi + width / 2, 0), xytext=(0, 3), textcoords="offset points", ha="center", va="bottom", fontsize=7, color=KL_COLOUR, rotation=90)
    ax2.set_ylabel("KL(group weights || uniform) [nats]")
    top = float(np.nanmax(kls)) if finite.any() else 0.0
    ax2.set_ylim(0, max(top * 1.15, 1e-3))
    ax.set_xticks(x, [display_name(g) for g in group_names], rotation=50, ha="right", fontsize=8)
    ax.set_xlim(-0.7, len(group_names) - 0.3)
    ax.grid(axis="y", alpha=0.3)
    ax.set_axisbelow(True)
    title = f"{display_name(affordance)}: feature-group importance"
    if n_splits:
        title += f" (mean over {n_splits} splits)"
    ax.set_title(title)
    ax.legend(handles=[bars_sum, bars_kl], loc="upper right", fontsize=8, frameon=False)
    return fig


def selection_overview(affordances: list[str], group_names: list[str], sums: np.ndarray) -> Figure:
    """Heatmap of the group shares of every affordance (rows) and group (columns), in percent."""
    sums = np.asarray(sums, dtype=float)
    fig = Figure(figsize=(1.0 + 0.55 * len(group_names), 1.6 + 0.32 * len(affordances)), dpi=100, layout="constrained")
    ax = fig.add_subplot()
    image = ax.imshow(100 * sums, cmap="viridis", aspect="auto", vmin=0)
    for i in range(sums.shape[0]):
        for j in range(sums.shape[1]):
            value = 100 * sums[i, j]
            colour = "black" if value > 0.6 * 100 * np.nanmax(sums) else "white"
            ax.text(j, i, f"{value:.0f}", ha="center", va="center", fontsize=6.5, color=colour)
    ax.set_xticks(np.arange(len(group_names)), [display_name(g) for g in group_names], rotation=50, ha="right", fontsize=8)
    ax.set_yticks(np.arange(len(affordances)), [display_name(a) for a in affordances], fontsize=8)
    ax.set_title("Share of the transform's magnitude per feature group [%]")
    fig.colorbar(image, ax=ax, shrink=0.8, label="% of $\\|L\\|_1$")
    return fig


def kl_heatmap(names: list[str], matrix: np.ndarray, k_nearest: int = 3) -> Figure:
    """The full asymmetric KL matrix (log colour scale), the ``k`` nearest of each row marked."""
    matrix = np.asarray(matrix, dtype=float)
    n = len(names)
    off = ~np.eye(n, dtype=bool)
    values = matrix[off]
    positive = values[values > 0]
    masked = np.ma.masked_where(~off | ~(matrix > 0), matrix)
    fig = Figure(figsize=(2.5 + 0.36 * n, 1.8 + 0.34 * n), dpi=100, layout="constrained")
    ax = fig.add_subplot()
    cmap = LinearSegmentedColormap.from_list("kl", ["#fff7bc", "#fd8d3c", "#7f0000"]).with_extremes(bad="#d9d9d9")
    norm = LogNorm(vmin=float(positive.min()), vmax=float(positive.max())) if positive.size else None
    image = ax.imshow(masked, cmap=cmap, norm=norm, aspect="equal")
    for a in range(n):
        row = [(matrix[a, b], b) for b in range(n) if b != a]
        for rank, (_, b) in enumerate(sorted(row)[:k_nearest]):
            ax.text(b, a, str(rank + 1), ha="center", va="center", fontsize=7, color="black", fontweight="bold",
                    path_effects=[patheffects.withStroke(linewidth=2, foreground="white")])
    labels = [display_name(x) for x in names]
    ax.set_xticks(np.arange(n), labels, rotation=60, ha="right", fontsize=8)
    ax.set_yticks(np.arange(n), labels, fontsize=8)
    ax.set_xlabel("approximating affordance b")
    ax.set_ylabel("affordance a")
    ax.set_title("KL($P_a$ || $P_b$) between magnitude distributions\n(numbers: 3 nearest b of each a; diagonal 0)", fontsize=10)
    if norm is not None:
        fig.colorbar(image, ax=ax, shrink=0.8, label="KL [nats], log scale")
    return fig


#: Maps per row of an importance panel (a predict batch can hold many objects).
PANEL_COLUMNS = 6


def importance_panel(affordance: str, images: list[np.ndarray], captions: list[str]) -> Figure:
    """Rendered importance maps of several objects side by side (rows of at most ``PANEL_COLUMNS``),
    with the blue-red colour bar."""
    n = max(len(images), 1)
    n_rows, n_columns = -(-n // PANEL_COLUMNS), min(n, PANEL_COLUMNS)
    fig = Figure(figsize=(2.6 * n_columns + 0.9, 3.3 * n_rows), dpi=100, layout="constrained")
    axes = fig.subplots(n_rows, n_columns, squeeze=False).ravel()
    for ax, image, caption in zip(axes, images, captions):
        ax.imshow(image, interpolation="nearest")
        ax.set_title(caption, fontsize=8)
    for ax in axes:
        ax.set_xticks([])
        ax.set_yticks([])
    for ax in axes[len(images) :]:
        ax.set_axis_off()  # the rest of the last row
    colourbar = fig.colorbar(ScalarMappable(cmap=BLUE_RED), ax=list(axes), shrink=0.85, label="point importance / max")
    colourbar.set_ticks([0, 0.5, 1])
    fig.suptitle(f"{display_name(affordance)}: where the selected point features lie", fontsize=10)
    return fig


def lift_plot(affordances: list[str], parts: list[str], lifts: np.ndarray, lows: np.ndarray, highs: np.ndarray,
              confidence: float) -> Figure:
    """Fig. 5 measured: per part-bound affordance its lift with the interval; 1 = no more than the part's size."""
    lifts, lows, highs = (np.asarray(a, dtype=float) for a in (lifts, lows, highs))
    fig = Figure(figsize=(7.5, 0.45 * max(len(affordances), 1) + 1.4), dpi=100)
    fig.subplots_adjust(left=0.34, right=0.97, top=0.88, bottom=0.8 / (0.45 * max(len(affordances), 1) + 1.4))
    ax = fig.add_subplot()
    y = np.arange(len(affordances))[::-1]
    finite = np.isfinite(lifts)
    err = np.vstack([lifts - np.where(np.isfinite(lows), lows, lifts), np.where(np.isfinite(highs), highs, lifts) - lifts])
    ax.errorbar(lifts[finite], y[finite], xerr=err[:, finite], fmt="o", color=SUM_COLOUR, ecolor="#777", capsize=3)
    for yi in y[~finite]:
        ax.annotate("not measurable", (1, yi), xytext=(4, 0), textcoords="offset points", va="center", fontsize=8, color="#a33")
    ax.axvline(1.0, color="#a33", lw=1, ls="--")
    ax.set_yticks(y)
    ax.set_yticklabels([f"{display_name(a)} ({p})" for a, p in zip(affordances, parts)], fontsize=8)
    ax.set_xscale("log")
    ax.set_xlabel("lift: importance share on the part / the part's share of the points (log)")
    ax.set_title(f"Importance on the afforded part, mean over objects with {confidence:.0%} bootstrap interval", fontsize=9)
    return fig


#: One colour per scored method of the transfer figure, in table order.
METHOD_COLOURS = ("#3b6ea8", "#7fa65a", "#e08a2c", "#9c5fa8", "#1b3b63")


def transfer_auc_bars(affordances: list[str], methods: dict[str, str], auc: np.ndarray, f1: np.ndarray,
                      always_positive_f1: np.ndarray) -> Figure:
    """Synthetic to real: per affordance, each method's ROC AUC (top) and F1 beside always-positive (bottom).

    Parameters
    ----------
    affordances : the scored affordances (rows of ``auc`` and ``f1``)
    methods : method key -> display name (columns of ``auc`` and ``f1``)
    auc, f1 : ndarray (n_affordances, n_methods); NaN where a method did not run
    always_positive_f1 : ndarray (n_affordances,)
    """
    names = [display_name(a) for a in affordances]
    x = np.arange(len(affordances))
    width = 0.8 / max(len(methods), 1)
    fig = Figure(figsize=(max(6.0, 0.55 * len(affordances) + 2.0), 6.0))
    top, bottom = fig.subplots(2, 1, sharex=True)
    for j, (label, colour) in enumerate(zip(methods.values(), METHOD_COLOURS)):
        offset = (j - (len(methods) - 1) / 2) * width
        top.bar(x + offset, np.nan_to_num(auc[:, j]), width, color=colour, label=label)
        bottom.bar(x + offset, np.nan_to_num(f1[:, j]), width, color=colour, label=label)
    top.axhline(0.5, color="black", linewidth=0.8, linestyle="--")
    top.set_ylim(0, 1)
    top.set_ylabel("ROC AUC (0.5 = chance)")
    top.legend(ncol=len(methods), fontsize=8, loc="lower right")
    bottom.scatter(x, always_positive_f1, marker="_", s=400, color="black", zorder=3, label="always positive")
    bottom.set_ylim(0, 1)
    bottom.set_ylabel("F1")
    bottom.legend(fontsize=8, loc="upper right")
    bottom.set_xticks(x)
    bottom.set_xticklabels(names, rotation=45, ha="right", fontsize=8)
    fig.tight_layout()
    return fig


def domain_shift_bars(group_names: list[str], auc: np.ndarray) -> Figure:
    """Per feature group: how well a classifier tells synthetic from real captures (0.5 = not at all)."""
    y = np.arange(len(group_names))[::-1]
    fig = Figure(figsize=(6.0, 0.28 * len(group_names) + 1.2))
    ax = fig.subplots()
    ax.barh(y, np.nan_to_num(auc) - 0.5, left=0.5, color=SUM_COLOUR)
    ax.axvline(0.5, color="black", linewidth=0.8)
    ax.set_yticks(y)
    ax.set_yticklabels([display_name(g) for g in group_names], fontsize=8)
    ax.set_xlim(0.3, 1.0)
    ax.set_xlabel("synthetic vs real ROC AUC, one group at a time (object-grouped folds)")
    fig.tight_layout()
    return fig
