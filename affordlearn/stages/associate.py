"""``affordlearn associate``: how affordances relate, by KL divergence between their transforms.

Each affordance's per-split column-magnitude vectors are samples of a multivariate Gaussian
(shrinkage covariance, see :mod:`affordlearn.analysis.association`); the KL divergence of every
ordered pair fills an asymmetric matrix whose row minima give Table 2. ``associate.divergence``
(default ``kl``, the paper's) chooses the divergence Table 2 ranks by; the stage always also writes
``divergences.{csv,md}``: how many of the paper's neighbours, and of the neighbours its text singles
out, appear under each divergence, and how often Spraying is a neighbour.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from affordlearn import artifacts
from affordlearn.analysis import figures
from affordlearn.analysis.association import (DIVERGENCES, PAPER_CLAIMED_NEIGHBOURS, SHRINKAGE_ESTIMATORS,
                                              divergence_matrix, nearest_affordances, shrunk_gaussian)
from affordlearn.analysis.selection import column_magnitudes, per_split_normalised_weights
from affordlearn.analysis.table2 import comparison_markdown, shared_by_chance, table2_frame, table2_latex, table2_markdown
from affordlearn.errors import AffordlearnError
from affordlearn.files import read_columns, read_labels
from affordlearn.stages._analysis import save_figure, trained_affordances
from affordlearn.stages._common import hydra_stage

FLOAT_FORMAT = "%.10g"


def divergence_robustness(names: list[str], matrices: dict[str, np.ndarray], k: int) -> pd.DataFrame:
    """Per divergence: neighbours shared with the paper's Table 2 (and by chance), the neighbours the
    paper's text singles out that appear (``claimed_found`` of ``claimed_total``), and the number of
    rows listing Spraying among their ``k`` nearest."""
    rows = []
    for divergence, matrix in matrices.items():
        table = table2_frame(names, nearest_affordances(matrix, names, k))
        nearest = {r["affordance"]: {r[f"nearest_{i}"] for i in range(1, k + 1)} for _, r in table.iterrows()}
        claimed = [(a, b) for a, listed in PAPER_CLAIMED_NEIGHBOURS.items() if a in nearest for b in listed]
        found = [f"{a}: {b}" for a, b in claimed if b in nearest[a]]
        rows.append({
            "divergence": divergence,
            "shared_with_paper": int(pd.to_numeric(table["shared_with_paper"], errors="coerce").fillna(0).sum()),
            "shared_by_chance": round(shared_by_chance(table, k), 2),
            "claimed_found": len(found),
            "claimed_total": len(claimed),
            "claimed_found_pairs": "; ".join(found),
            "rows_listing_spraying": sum("spraying" in v for a, v in nearest.items() if a != "spraying"),
        })
    return pd.DataFrame(rows)


def divergence_markdown(frame: pd.DataFrame) -> str:
    lines = ["| divergence | shared with the paper's Table 2 (by chance) | singled-out neighbours found | "
             "rows listing Spraying |", "|:--|--:|--:|--:|"]
    for _, r in frame.iterrows():
        lines.append(f"| {r['divergence']} | {r['shared_with_paper']} ({r['shared_by_chance']:.1f}) | "
                     f"{r['claimed_found']} of {r['claimed_total']} | {r['rows_listing_spraying']} |")
    return "\n".join(lines) + "\n"


def run(cfg) -> artifacts.Artifact:
    train = artifacts.resolve_input(cfg, "train")
    features = artifacts.upstream(cfg.outputs_root, train, "features")
    settings = cfg.associate  # estimator and divergence: checked in preflight (config_check.RULES)

    def build(out: artifacts.Staging) -> None:
        columns = read_columns(features)
        _, affordances = read_labels(features)
        transforms = trained_affordances(train, affordances, len(columns), out)

        names, gaussians, fits = [], [], []
        for affordance, L in transforms.items():
            magnitudes = column_magnitudes(L)
            if settings.normalise_splits:
                samples, kept = per_split_normalised_weights(magnitudes)
                dropped = int((~kept).sum())
            else:
                samples, dropped = magnitudes, 0
            try:
                gaussian = shrunk_gaussian(samples, settings.estimator)
            except ValueError as err:
                out.skip(affordance, f"no Gaussian over its {samples.shape[0]} magnitude vectors: {err}")
                continue
            names.append(affordance)
            gaussians.append(gaussian)
            fits.append({"affordance": affordance, "n_samples": gaussian.n_samples, "dropped_zero_splits": dropped,
                         "shrinkage": gaussian.shrinkage, "mean_variance": float(np.trace(gaussian.cov) / gaussian.dim)})
        if len(names) < int(settings.k_nearest) + 1:
            raise AffordlearnError(
                f"{train.path / 'models'}: {len(names)} usable affordance(s); Table 2 needs at least {int(settings.k_nearest) + 1}"
            )

        k = int(settings.k_nearest)
        matrices = {name: divergence_matrix(gaussians, name) for name in DIVERGENCES}
        matrix = matrices[str(settings.divergence)]
        nearest = nearest_affordances(matrix, names, k)
        robustness = divergence_robustness(names, matrices, k)
        robustness.to_csv(out.dir / "divergences.csv", index=False)
        (out.dir / "divergences.md").write_text(divergence_markdown(robustness))
        pd.DataFrame(matrix, index=pd.Index(names, name="affordance"), columns=names).to_csv(out.dir / "kl.csv", float_format=FLOAT_FORMAT)
        pd.DataFrame(fits).to_csv(out.dir / "gaussians.csv", index=False, float_format=FLOAT_FORMAT)
        table = table2_frame(names, nearest)
        table.to_csv(out.dir / "table2.csv", index=False, float_format=FLOAT_FORMAT)
        (out.dir / "table2.md").write_text(table2_markdown(table))
        (out.dir / "table2.tex").write_text(table2_latex(table))
        (out.dir / "table2_vs_paper.md").write_text(comparison_markdown(table))
        save_figure(figures.kl_heatmap(names, matrices["kl"], k), out.dir / "kl_heatmap",
                    list(settings.formats), dpi=int(settings.dpi))

        off_diagonal = matrix[~np.eye(len(names), dtype=bool)]
        out.count(affordances=len(names), dims=len(columns),
                  shared_with_paper=int(pd.to_numeric(table["shared_with_paper"], errors="coerce").fillna(0).sum()),
                  shared_with_paper_by_chance=round(shared_by_chance(table, int(settings.k_nearest)), 2),
                  max_asymmetry=float(np.max(np.abs(matrix - matrix.T))))
        out.note("estimator", f"{settings.estimator}: {SHRINKAGE_ESTIMATORS[settings.estimator]}")
        out.note("samples", "one per split: the column norms of L" + (", normalised to sum 1 per split (all-zero splits dropped)" if settings.normalise_splits else ""))
        out.note("kl", "kl.csv[a, b] = Table 2's divergence of (a, b) in nats; Table 2 lists, per row a, the b with the "
                       "smallest values; kl_heatmap shows KL(P_a || P_b)")
        out.note("divergence", f"{settings.divergence}: {DIVERGENCES[str(settings.divergence)]}")
        out.note("kl_range", {"min": float(off_diagonal.min()), "max": float(off_diagonal.max())})

    return artifacts.produce(cfg, "associate", config={"associate": settings}, inputs={"train": train, "features": features}, build=build)


main = hydra_stage("associate", run)
