"""``affordlearn select``: which feature groups each affordance's transforms keep (Fig. 3-4).

Per affordance: the mean over splits of the column norms of ``L`` (on standardised features),
normalised to sum 1; per group the sum of those weights and the KL divergence of the group's
normalised weights from uniform; one barplot per affordance and an overview heatmap.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from affordlearn import artifacts
from affordlearn.analysis import figures
from affordlearn.analysis.selection import column_magnitudes, group_kl_to_uniform, group_sums, mean_normalised_weights
from affordlearn.files import read_columns, read_groups, read_labels
from affordlearn.stages._analysis import save_figure, trained_affordances
from affordlearn.stages._common import hydra_stage

FLOAT_FORMAT = "%.10g"


def run(cfg) -> artifacts.Artifact:
    train = artifacts.resolve_input(cfg, "train")
    features = artifacts.upstream(cfg.outputs_root, train, "features")

    def build(out: artifacts.Staging) -> None:
        columns = read_columns(features)
        groups = read_groups(features, len(columns))
        _, affordances = read_labels(features)
        transforms = trained_affordances(train, affordances, len(columns), out)
        names = list(transforms)
        group_names = [g.name for g in groups]

        weights = np.array([mean_normalised_weights(column_magnitudes(transforms[a])) for a in names])
        sums = np.array([group_sums(w, groups) for w in weights])
        kls = np.array([group_kl_to_uniform(w, groups) for w in weights])

        pd.DataFrame(weights, index=pd.Index(names, name="affordance"), columns=columns).to_csv(
            out.dir / "weights.csv", float_format=FLOAT_FORMAT
        )
        pd.DataFrame(sums, index=pd.Index(names, name="affordance"), columns=group_names).to_csv(
            out.dir / "group_weights.csv", float_format=FLOAT_FORMAT
        )
        pd.DataFrame(kls, index=pd.Index(names, name="affordance"), columns=group_names).to_csv(
            out.dir / "group_kl.csv", float_format=FLOAT_FORMAT
        )

        formats = list(cfg.select.formats)
        for i, affordance in enumerate(names):
            fig = figures.selection_barplot(affordance, group_names, sums[i], kls[i], n_splits=transforms[affordance].shape[0])
            save_figure(fig, out.dir / "figures" / affordance, formats, dpi=int(cfg.select.dpi))
        save_figure(figures.selection_overview(names, group_names, sums), out.dir / "figures" / "overview", formats, dpi=int(cfg.select.dpi))

        out.count(affordances=len(names), groups=len(groups), columns=len(columns),
                  splits={a: int(transforms[a].shape[0]) for a in names})
        out.note("weights", "mean over splits of ||L[:, j]||_2 (L acts on standardised features), normalised to sum 1")
        out.note("group_kl", "KL(group weights / their sum || uniform) in nats = log(width) - entropy; NaN when the whole group is zero")
        all_zero = {a: [g for g, s in zip(group_names, sums[i]) if s == 0] for i, a in enumerate(names)}
        out.note("groups_fully_pruned", {a: z for a, z in all_zero.items() if z})

    return artifacts.produce(
        cfg, "select", config={"select": cfg.select}, inputs={"train": train, "features": features}, build=build
    )


main = hydra_stage("select", run)
