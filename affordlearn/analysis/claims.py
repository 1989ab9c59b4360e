"""The paper's claims, each checked against this run's tables with a verdict and its uncertainty.

Every function takes the frames the stages wrote (Table 1, the ablation, the divergence
robustness table, the group weights, the lift table, the seed spread) and returns one
:class:`Claim`. Verdicts:

- ``holds``: the measurement agrees and the test (where there is one) supports it;
- ``not supported``: the point estimate agrees but the difference is not significant;
- ``does not hold``: the measurement contradicts it (or a test is significant the other way);
- ``not measured``: the input is missing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from affordlearn.analysis.association import PAPER_CLAIMED_NEIGHBOURS
from affordlearn.text import display_name
from affordlearn.evaluation.paper import METHODS, PAPER_AVERAGE_KEPT_PERCENT

HOLDS, NOT_SUPPORTED, DOES_NOT_HOLD, NOT_MEASURED = "holds", "not supported", "does not hold", "not measured"

#: "about 37 %": within this many percentage points (our tolerance, stated in the checklist)
KEPT_TOLERANCE_POINTS = 5.0
#: "d = 3 loses nothing": no larger d gains more than this mean F1 (and none significantly)
D3_TOLERANCE_F1 = 0.01


@dataclass(frozen=True)
class Claim:
    claim: str
    measured: str
    verdict: str


def best_average(table1: pd.DataFrame, alpha: float, seeds: pd.DataFrame | None = None) -> Claim:
    """LMCA-R has the best average F1: highest average, and significantly above each baseline
    by the Wilcoxon signed-rank test over affordances."""
    claim = "LMCA-R has the best average F1 (paper: 0.70 against 0.63-0.69)"
    average = table1[table1["affordance"] == "average"]
    if not len(average) or "knn_vs_lmca_p" not in table1.columns:
        return Claim(claim, "no Table 1 with tests", NOT_MEASURED)
    average = average.iloc[0]
    ours = float(average["lmca_f1"])
    parts, verdict = [], HOLDS
    for method, name in METHODS.items():
        if method == "lmca" or not np.isfinite(average[f"{method}_f1"]):
            continue
        diff, p = float(average[f"{method}_lmca_minus_f1"]), float(average[f"{method}_vs_lmca_p"])
        parts.append(f"{diff:+.3f} vs {name} (Wilcoxon p = {p:.3g})")
        significant = np.isfinite(p) and p < alpha
        if diff <= 0:  # below a baseline, significantly or not
            verdict = DOES_NOT_HOLD
        elif not significant and verdict == HOLDS:
            verdict = NOT_SUPPORTED
    measured = f"LMCA-R {ours:.3f}\u00b1{float(average['lmca_f1_se']):.3f}; " + ", ".join(parts)
    if seeds is not None and len(seeds):
        measured += f"; best in {int(seeds['lmca_best'].astype(bool).sum())} of {len(seeds)} seeds"
    return Claim(claim, measured, verdict)


def kept_share(table1: pd.DataFrame, seeds: pd.DataFrame | None = None) -> Claim:
    claim = f"LMCA-R keeps about {PAPER_AVERAGE_KEPT_PERCENT} % of the features (within {KEPT_TOLERANCE_POINTS:.0f} points)"
    average = table1[table1["affordance"] == "average"]
    if not len(average):
        return Claim(claim, "no Table 1", NOT_MEASURED)
    average = average.iloc[0]
    kept, se = float(average["lmca_kept_percent"]), float(average.get("lmca_kept_percent_se", np.nan))
    measured = f"{kept:.1f} % \u00b1 {se:.1f} (SE over splits)"
    values = [kept]
    if seeds is not None and len(seeds) > 1:
        values = seeds["lmca_kept_percent"].to_numpy(float)
        measured += f"; over {len(values)} seeds {values.mean():.1f} \u00b1 {values.std(ddof=1):.1f} (range {values.min():.1f}-{values.max():.1f})"
    inside = all(abs(v - PAPER_AVERAGE_KEPT_PERCENT) <= KEPT_TOLERANCE_POINTS for v in values)
    return Claim(claim, measured, HOLDS if inside else DOES_NOT_HOLD)


def d3_loses_nothing(ablation: pd.DataFrame | None, alpha: float) -> Claim:
    claim = f"d = 3 loses nothing against larger d (no larger d better by more than {D3_TOLERANCE_F1} F1, none significantly)"
    if ablation is None or not len(ablation) or "p_vs_d3" not in ablation.columns:
        return Claim(claim, "no ablation with tests (evaluate ablation=true)", NOT_MEASURED)
    larger = ablation[ablation["d"] > 3]
    if not len(larger):
        return Claim(claim, "the ablation has no d above 3", NOT_MEASURED)
    parts, verdict = [], HOLDS
    for _, r in larger.iterrows():
        delta, p = float(r["delta_f1_vs_d3"]), float(r["p_vs_d3"])
        parts.append(f"d={int(r['d'])}: {delta:+.3f} (p = {p:.3g}; {int(r['n_better_than_d3'])} affordances better, "
                     f"{int(r['n_worse_than_d3'])} worse)")
        if delta > D3_TOLERANCE_F1 and np.isfinite(p) and p < alpha:
            verdict = DOES_NOT_HOLD
    return Claim(claim, "; ".join(parts), verdict)


def table2_neighbours(divergences: pd.DataFrame | None, n_affordances: int, k: int = 3) -> list[Claim]:
    """The neighbours the paper's text singles out, under each divergence."""
    listed = ", ".join(f"{display_name(a)} near {', '.join(display_name(b) for b in bs)}"
                       for a, bs in PAPER_CLAIMED_NEIGHBOURS.items())
    claim = f"Table 2 neighbours ({listed})"
    if divergences is None or not len(divergences):
        return [Claim(claim, "no associate divergence table", NOT_MEASURED)]
    out = []
    for _, r in divergences.iterrows():
        total, found = int(r["claimed_total"]), int(r["claimed_found"])
        chance = total * k / max(n_affordances - 1, 1)
        measured = (f"{found} of {total} found ({r['claimed_found_pairs'] or 'none'}); random neighbours would find "
                    f"{chance:.1f}; all rows: {int(r['shared_with_paper'])} shared with the paper (chance "
                    f"{float(r['shared_by_chance']):.1f}); Spraying is a neighbour of {int(r['rows_listing_spraying'])} rows")
        if total == 0:
            verdict = NOT_MEASURED
        elif found == total:
            verdict = HOLDS
        elif found > chance:
            verdict = NOT_SUPPORTED
        else:
            verdict = DOES_NOT_HOLD
        out.append(Claim(f"{claim} under {r['divergence']}", measured, verdict))
    return out


def group_emphasis(group_weights: pd.DataFrame | None, affordance: str, groups: list[str], what: str) -> Claim:
    """An affordance puts more weight on ``groups`` than the average affordance does (ranked among all)."""
    claim = f"Fig. 3: {display_name(affordance)} emphasises {what}"
    if group_weights is None or affordance not in group_weights.index:
        return Claim(claim, f"no group weights for {affordance}", NOT_MEASURED)
    present = [g for g in groups if g in group_weights.columns]
    if not present:
        return Claim(claim, f"no group among {', '.join(groups)}", NOT_MEASURED)
    share = group_weights[present].sum(axis=1)
    ratio = float(share[affordance] / share.mean()) if share.mean() > 0 else float("nan")
    rank = int((share > share[affordance]).sum()) + 1
    top = group_weights.loc[affordance].idxmax()
    measured = (f"share {share[affordance]:.3f} = {ratio:.2f} x the mean over {len(share)} affordances "
                f"(rank {rank} of {len(share)}); its largest group: {top}")
    if ratio > 1 and rank <= max(3, len(share) // 4):
        verdict = HOLDS
    elif ratio > 1:
        verdict = NOT_SUPPORTED
    else:
        verdict = DOES_NOT_HOLD
    return Claim(claim, measured, verdict)


def part_lift(lift: pd.DataFrame | None, affordance: str) -> Claim:
    claim = f"Fig. 5: importance concentrates on the {display_name(affordance).lower()} part (lift above 1)"
    if lift is None or affordance not in set(lift["affordance"]):
        return Claim(claim, "no lift measured (needs synth part labels)", NOT_MEASURED)
    r = lift.set_index("affordance").loc[affordance]
    if r["status"] != "ok":
        return Claim(claim, str(r["status"]), NOT_MEASURED)
    measured = (f"{r['parts']}: lift {r['lift']:.2f} [{r['lift_low']:.2f}, {r['lift_high']:.2f}] over "
                f"{int(r['n_objects'])} objects (importance share {r['mass_share']:.3f}, point share {r['point_share']:.3f})")
    if np.isfinite(r["lift_low"]) and r["lift_low"] > 1:
        verdict = HOLDS
    elif np.isfinite(r["lift_high"]) and r["lift_high"] < 1:
        verdict = DOES_NOT_HOLD
    else:
        verdict = NOT_SUPPORTED
    return Claim(claim, measured, verdict)


def checklist_markdown(claims: list[Claim]) -> str:
    lines = ["| claim | measured (uncertainty) | verdict |", "|:--|:--|:--|"]
    for c in claims:
        lines.append(f"| {c.claim} | {c.measured.replace('|', '/')} | **{c.verdict}** |")
    return "\n".join(lines) + "\n"
