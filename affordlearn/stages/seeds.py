"""``affordlearn seeds``: how much Table 1's averages move with the seed of the dataset and the splits.

``make paper-tables-seeds`` runs synth -> extract -> train -> evaluate once per extra seed, each in
its own outputs root ``<outputs_root>/seeds/<seed>/`` (so "the latest artifact" inside one seed's
run is always that seed's, and the main run's "latest" is untouched). This stage compares the main
run's seed (``seed``, from ``make paper-tables``) with ``seeds.extra``: for each it reads the
evaluate artifact whose train artifact was made with that seed, from the seed's own root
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

import pandas as pd

from affordlearn import artifacts
from affordlearn.analysis.seeds import seed_row, spread_figure, spread_frame, spread_markdown, transfer_columns
from affordlearn.errors import AffordlearnError
from affordlearn.stages._analysis import save_figure
from affordlearn.stages._common import hydra_stage

log = logging.getLogger("affordlearn.seeds")


def seed_root(outputs_root: str | Path, seed: int) -> Path:
    """Where ``make paper-tables-seeds`` puts one seed's pipeline."""
    return Path(outputs_root) / "seeds" / str(int(seed))


def evaluate_for_seed(outputs_root: str | Path, seed: int) -> tuple[artifacts.Artifact, Path]:
    """The evaluate artifact made with ``seed`` (:func:`affordlearn.artifacts.choose` among several): from
    its seed root, else the main root."""
    for root in (seed_root(outputs_root, seed), Path(outputs_root)):
        trains = [t for t in artifacts.complete_artifacts(root, "train") if int(t.config.get("seed", -1)) == int(seed)]
        found = artifacts.made_from(root, "evaluate", trains)
        if found:
            return artifacts.choose(root, "evaluate", found, f" made with seed {seed}",
                                    f"keep one per seed in {root} (make paper-tables-seeds makes one)"), root
    raise AffordlearnError(f"{seed_root(outputs_root, seed) / 'evaluate'}: no complete evaluate artifact for seed {seed} "
                           f"(nor in {Path(outputs_root) / 'evaluate'}); run `make paper-tables-seeds` (or "
                           f"`make paper-tables SEED={seed}`) first")


def transfer_for(root: Path, evaluate: artifacts.Artifact, real: str) -> artifacts.Artifact | None:
    """The transfer artifact in ``root`` scored with ``evaluate``'s train artifact on the labelled
    folder named ``real`` (None: none)."""
    train = artifacts.upstream(root, evaluate, "train")
    found = [t for t in artifacts.made_from(root, "transfer", train) if Path(artifacts.real_dataset(t)).name == real]
    return (artifacts.choose(root, "transfer", found, f" made from train {train.key} on {real}", "inputs.transfer")
            if found else None)


def run(cfg) -> artifacts.Artifact:
    outputs_root = cfg.outputs_root
    seeds = [int(cfg.seed)] + [int(s) for s in cfg.seeds.extra]
    if len(set(seeds)) != len(seeds) or len(seeds) < 2:
        raise AffordlearnError(f"seeds.extra={list(cfg.seeds.extra)}: give at least one seed other than seed={int(cfg.seed)}, "
                               "each once")
    found = {s: evaluate_for_seed(outputs_root, s) for s in seeds}
    evaluations = {s: art for s, (art, _) in found.items()}
    real = str(cfg.seeds.real)
    transfers = {s: t for s, (art, root) in found.items() if (t := transfer_for(root, art, real)) is not None}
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
    return artifacts.produce(cfg, "seeds", config={"seeds": seeds, "real": real},
                             inputs=inputs, build=build)


main = hydra_stage("seeds", run)
