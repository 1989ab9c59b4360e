"""``affordlearn report``: Table 1, the comparison with the paper, Table 2 and every figure on one
Markdown page and one self-contained HTML page, with the dataset, configs and artifact keys that
produced them. Prints the HTML report's path as its last line.
"""

from __future__ import annotations

import json
import logging
import time
from pathlib import Path

from affordlearn import artifacts, files
from affordlearn.analysis import claims as checks
from affordlearn.analysis import report as doc
from affordlearn.analysis.seeds import transfer_spread_text
from affordlearn.errors import AffordlearnError
from affordlearn.text import display_name
from affordlearn.stages import stage_rank
from affordlearn.stages._analysis import provenance_chain
from affordlearn.stages._common import hydra_stage

INPUT_STAGES = ("evaluate", "select", "associate", "project")

log = logging.getLogger("affordlearn.report")


def _finished(art: artifacts.Artifact) -> str:
    stamp = float(art.manifest.get("timings", {}).get("finished_unix", 0.0))
    return time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime(stamp)) if stamp else ""


def _compact(config: dict) -> str:
    text = json.dumps(config, sort_keys=True, separators=(",", ":"), default=str)
    return text.replace("|", "\\|")


class _Figures:
    """Copies figures into the report artifact and makes image blocks that point at the copies."""

    def __init__(self, out_dir: Path):
        self.out_dir = out_dir
        self.count = 0

    def block(self, source: Path, relative: str, caption: str) -> doc.Block:
        data = source.read_bytes()
        target = self.out_dir / relative
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_bytes(data)
        self.count += 1
        return doc.image(relative, data, caption)

    def of(self, art: artifacts.Artifact, name: str, caption: str, keyed: bool = False) -> doc.Block:
        """The figure ``name`` of ``art``, copied to ``figures/<its stage>/[<its key>/]<its file name>``
        (``keyed``: a stage the report shows more than once, such as transfer)."""
        folder = f"figures/{art.stage}/{art.key}" if keyed else f"figures/{art.stage}"
        return self.block(art.file(name), f"{folder}/{Path(name).name}", caption)


def _per_affordance_figures(figures: _Figures, art: artifacts.Artifact, affordances, caption: str) -> list[doc.Block]:
    """``figures/<affordance>.png`` of ``art`` for each affordance, copied to ``figures/<stage>/`` and
    captioned "<Affordance>: <caption>"."""
    return [figures.of(art, f"figures/{affordance}.png", f"{display_name(affordance)}: {caption}")
            for affordance in affordances]


def _opening(heading: str, text: str, level: int = 2) -> list[doc.Block]:
    """A section's first blocks: its heading and the paragraph that says what it shows."""
    return [doc.heading(heading, level), doc.paragraph(text)]


def _alpha(evaluate: artifacts.Artifact) -> float:
    return float(evaluate.config.get("evaluate", {}).get("alpha", 0.05))


def significance_sentences(table1, alpha: float) -> str:
    """What the paired tests of Table 1 support, in words (no claim beyond them)."""
    import numpy as np

    from affordlearn.evaluation.paper import METHODS
    from affordlearn.evaluation.tables import LMCA_BETTER, LMCA_WORSE

    if "knn_vs_lmca_mark" not in table1.columns:
        return "This Table 1 carries no paired tests (an evaluate artifact from before they were added)."
    rows = table1[(table1["affordance"] != "average") & (table1["status"] == "ok")]
    average = table1[table1["affordance"] == "average"].iloc[0]
    n = len(rows)
    parts = []
    for method, name in METHODS.items():
        if method == "lmca" or not np.isfinite(average[f"{method}_f1"]):
            continue
        marks = rows[f"{method}_vs_lmca_mark"].fillna("")
        better, worse = int((marks == LMCA_BETTER).sum()), int((marks == LMCA_WORSE).sum())
        p = float(average[f"{method}_vs_lmca_p"])
        diff = float(average[f"{method}_lmca_minus_f1"])
        on_average = (f"on average LMCA-R is {'above' if diff > 0 else 'below'} it by {abs(diff):.3f} F1, "
                      + (f"significantly (Wilcoxon p = {p:.3g})" if np.isfinite(p) and p < alpha
                         else f"which the Wilcoxon test over affordances does not support (p = {p:.3g})"))
        parts.append(f"against {name}, LMCA-R is significantly better on {better} and significantly worse on {worse} "
                     f"of {n} affordances; {on_average}")
    expected = 3 * n * alpha
    return ("Paired tests at alpha = " + f"{alpha}: " + "; ".join(parts) + ". With "
            f"{3 * n} per-affordance tests about {expected:.1f} significant results are expected by chance alone "
            "(no multiple-comparison correction), so single marks are weak evidence; the counts and the average-row "
            "tests are the stronger statements.")


def _classification(evaluate: artifacts.Artifact) -> list[doc.Block]:
    alpha = _alpha(evaluate)
    blocks = _opening("1. Affordance classification (Table 1)",
        "F1 \u00b1 its standard error and accuracy (%) averaged over the test sides of the seeded 70/30 splits; LMCA-R "
        "also gives the share of feature columns its transform keeps; positives/negatives next to the affordance; best "
        "per row in bold. The splits overlap, so the standard error is Nadeau and Bengio's corrected one "
        "(variance inflated by n_test/n_train; the plain s/sqrt(J) is in table1.csv). An arrow on a baseline marks a "
        "significant difference to LMCA-R at alpha = " + f"{alpha}" + " (down: LMCA-R better; up: LMCA-R worse) by the "
        "corrected resampled t-test over the splits; on the Average row by the Wilcoxon signed-rank test over affordances.")
    blocks.append(doc.table(evaluate.file("table1.md").read_text(), f"Table 1 (evaluate artifact {evaluate.key})"))
    blocks.append(doc.paragraph(significance_sentences(files.read_table(evaluate, "table1.csv"), alpha)))
    blocks.append(doc.heading("Side by side with the paper", 3))
    blocks.append(doc.table(evaluate.file("paper_comparison.md").read_text(), "Ours next to the paper's Table 1"))
    ablation = evaluate.path / "ablation.md"
    if ablation.is_file():
        blocks.append(doc.heading("Ablation", 3))
        blocks.append(doc.table(ablation.read_text(), "Ablation"))
    return blocks


def _selection(select: artifacts.Artifact, figures: _Figures) -> list[doc.Block]:
    blocks = _opening("2. Feature selection (Fig. 3-4)",
        "Per affordance: the column norms of L (which acts on standardised features) averaged over the splits and "
        "normalised to sum 1. Left bars: each feature group's share; right bars: KL divergence between the group's "
        "normalised weights and the uniform distribution (0 = weight spread evenly inside the group).")
    blocks.append(figures.of(select, "figures/overview.png",
                             "Share of the transform's magnitude per feature group, all affordances"))
    blocks += _per_affordance_figures(figures, select, list(files.read_table(select, "group_weights.csv")["affordance"].astype(str)),
                                      "per-group weight and KL to uniform")
    return blocks


def _association(associate: artifacts.Artifact, figures: _Figures) -> list[doc.Block]:
    notes = associate.manifest.get("notes", {})
    blocks = _opening("3. Affordance association (Table 2)",
        "Each affordance's per-split magnitude vectors are treated as samples of a multivariate Gaussian; "
        f"covariance estimator: {notes.get('estimator', 'see manifest')}. "
        "The table lists, for each affordance a, the three affordances b with the smallest KL(P_a || P_b) "
        "(in parentheses, nats); KL is asymmetric, so b's neighbours need not include a.")
    blocks.append(doc.table(associate.file("table2.md").read_text(), f"Table 2 (associate artifact {associate.key})"))
    comparison = associate.path / "table2_vs_paper.md"
    if comparison.is_file():
        counts = associate.manifest.get("counts", {})
        shared, chance = counts.get("shared_with_paper"), counts.get("shared_with_paper_by_chance")
        caption = f"Nearest affordances, ours and the paper's: {shared} neighbours shared in total"
        if chance is not None:
            caption += f" (random neighbours would share {chance:.1f} on average)"
        blocks.append(doc.heading("Side by side with the paper's Table 2", 3))
        blocks.append(doc.table(comparison.read_text(), caption))
    robustness = associate.path / "divergences.md"
    if robustness.is_file():
        blocks.append(doc.heading("Does Table 2 depend on the divergence?", 3))
        blocks.append(doc.paragraph(
            "KL(P_a || P_b) is small whenever P_b is broad, so an affordance with few positives (Spraying: its splits' "
            "transforms vary a lot) comes out near many others. The symmetrised KL (Jeffreys divergence) charges that "
            "breadth back. Below, for each: the neighbours shared with the paper's Table 2, how many of the neighbours "
            "the paper's text singles out appear, and how many rows list Spraying."))
        blocks.append(doc.table(robustness.read_text(), "Table 2 under each divergence (associate.divergence picks the table above)"))
    blocks.append(figures.of(associate, "kl_heatmap.png",
                             "KL(P_a || P_b) for every ordered pair (log colour scale); 1-3 mark each row's nearest"))
    return blocks


def _projection(project: artifacts.Artifact, figures: _Figures) -> list[doc.Block]:
    blocks = _opening("4. Feature projection (Fig. 5)",
        "The weights of the point-based groups (gradient and brightness histograms, colour quantisation, FPFH) are "
        "renormalised; each object point's importance is the sum of the weights of the bins/codewords it fell in, "
        "divided by the maximum over the object: blue = 0, red = maximum, over the dimmed colour image.")
    rendered = files.read_table(project, "rendered.csv", optional=True)
    affordances = [] if rendered is None else list(dict.fromkeys(rendered["affordance"].astype(str)))
    blocks += _per_affordance_figures(figures, project, affordances, "per-point importance on positive objects")
    if not affordances:
        blocks.append(doc.paragraph("No importance maps were rendered (see the project artifact's manifest)."))
    lift = project.path / "lift.md"
    if lift.is_file():
        blocks.append(doc.heading("Fig. 5 measured: the lift on the afforded part", 3))
        blocks.append(doc.paragraph(
            "synth labels every pixel with the object part it shows. For each part-bound affordance (project.part_bound) "
            "the lift is the share of a capture's importance on the afforded part divided by that part's share of the "
            "object's points (1: no more than its size), computed with each split's own transform on that split's "
            "positive test captures, averaged per capture, then per object; the interval is a percentile bootstrap over "
            "objects. Bold: the whole interval lies above 1."))
        blocks.append(doc.table(lift.read_text(), f"Lift per part-bound affordance (project artifact {project.key})"))
        blocks.append(figures.of(project, "figures/lift.png",
                                 "Lift with its bootstrap interval (log scale; dashed: 1)"))
    return blocks


def _seed_stability(seeds: artifacts.Artifact, figures: _Figures) -> list[doc.Block]:
    blocks = _opening("Seed stability",
        "`make paper-tables-seeds` reran synth -> extract -> train -> evaluate with other seeds (a new synthetic dataset "
        "and new splits each); below, the spread of every Table 1 average over those seeds (seeds artifact "
        f"{seeds.key}).{transfer_spread_text(seeds)}", level=3)
    blocks.append(doc.table(seeds.file("spread.md").read_text(), "Table 1 averages over seeds"))
    blocks.append(figures.of(seeds, "figures/seed_spread.png",
                             "Average F1 per method and the share of features kept, one dot per seed; stars: the paper"))
    return blocks


def _checklist(inputs: dict, seeds: artifacts.Artifact | None, trained_on: str) -> list[doc.Block]:
    evaluate, select, associate, project = (inputs[s] for s in INPUT_STAGES)
    alpha = _alpha(evaluate)
    table1 = files.read_table(evaluate, "table1.csv")
    ablation = files.read_table(evaluate, "ablation.csv", optional=True)
    divergences = files.read_table(associate, "divergences.csv", optional=True)
    group_weights = files.read_table(select, "group_weights.csv", index_col="affordance")
    lift = files.read_table(project, "lift.csv", optional=True)
    per_seed = files.read_table(seeds, "seeds.csv") if seeds is not None else None
    n_affordances = int(associate.manifest.get("counts", {}).get("affordances", len(group_weights)))
    claims = [checks.best_average(table1, alpha, per_seed), checks.kept_share(table1, per_seed),
              checks.d3_loses_nothing(ablation, alpha),
              *checks.table2_neighbours(divergences, n_affordances),
              checks.group_emphasis(group_weights, "rolling", ["fpfh_r5cm"], "FPFH at 5 cm (its most important feature)"),
              checks.group_emphasis(group_weights, "stirring", ["dimensions", "elongation"],
                                    "the object's dimensions and elongation (on par with the shape features)"),
              *(checks.part_lift(lift, a) for a in ("handle_grasping", "cutting", "loop_grasping"))]
    blocks = _opening("Claims checklist",
        f"Each claim of the paper, measured on {trained_on}. holds: the measurement agrees and its test "
        "supports it; not supported: the estimate agrees but not significantly; does not hold: it contradicts the claim; "
        f"not measured: its input is missing. Tests at alpha = {alpha}; 'about 37 %' is taken as within "
        f"{checks.KEPT_TOLERANCE_POINTS:.0f} points. A group emphasis holds when the affordance's share of that group is above the "
        "mean share over affordances and ranks in the top quarter (at least top 3).")
    blocks.append(doc.table(checks.checklist_markdown(claims), f"The paper's claims on {trained_on}"))
    return blocks


def transfers_of(cfg, train: artifacts.Artifact) -> list[artifacts.Artifact]:
    """Every transfer of ``train``: ``inputs.transfer``, else per real dataset the one
    :func:`affordlearn.artifacts.choose` takes (several settings on one dataset: the default ones)."""
    if cfg.inputs.transfer:
        return [artifacts.resolve_input(cfg, "transfer", built_from=train)]
    outputs_root = cfg.outputs_root
    by_dataset: dict[str, list[artifacts.Artifact]] = {}
    for art in artifacts.made_from(outputs_root, "transfer", train):
        by_dataset.setdefault(artifacts.real_dataset(art), []).append(art)
    return [artifacts.choose(outputs_root, "transfer", found, f" of train {train.key} on {dataset}", "inputs.transfer",
                             given=cfg)
            for dataset, found in sorted(by_dataset.items())]


def _vote_sentence(transfer: artifacts.Artifact) -> str:
    notes = transfer.manifest.get("notes", {}).get("lmca_shared") or {}
    groups = ""
    if isinstance(notes, dict) and notes.get("groups") is not None:
        cnn = (f", and the first {notes['cnn_components']} principal components of the CNN embedding"
               if notes.get("cnn_components") else "")
        groups = f" LMCA-R shared's groups: {', '.join(notes['groups'])} ({notes['columns']} columns){cnn}."
    # evaluation/methods.py: how each method scores (one way each, no setting)
    return ("Every LMCA-R row scores a capture by a soft vote in the learnt space: each synthetic training "
            "capture votes with weight exp(-d^2), d in units of LMCA-R's margin, and each class's weights are "
            "averaged over its size, so the score is continuous and ROC AUC can rank by it. kNN's votes weigh one "
            "over their class's training size, since the real share of positives is unknown (a prior shift); this "
            "moves the calls at the 0.5 threshold, not the AUC." + groups)


def _transfer(transfers: list[artifacts.Artifact], trained_on: str, figures: _Figures) -> list[doc.Block]:
    if not transfers:
        return [doc.heading("5. Synthetic to real"), doc.paragraph(
            "Not run: no transfer artifact for this model (`affordlearn transfer captures=<labelled real folder>`; "
            "`make paper-tables` runs it when ../shared/data/doa-rgbd exists).")]
    return [block for transfer in transfers for block in _one_transfer(transfer, trained_on, figures)]


def _one_transfer(transfer: artifacts.Artifact, trained_on: str, figures: _Figures) -> list[doc.Block]:
    """One "Synthetic to real" section: the model of ``trained_on`` scored on one real dataset."""
    counts = transfer.manifest.get("counts", {})
    dataset = artifacts.real_dataset(transfer)
    blocks = [doc.heading(f"5. Synthetic to real: {Path(dataset).name}")]
    blocks.append(doc.paragraph(
        f"The model trained on {trained_on} only, scored on {counts.get('captures', '?')} real captures of "
        f"{counts.get('objects', '?')} objects ({dataset}) over the {counts.get('affordances', '?')} affordances "
        "with a positive and a negative real object. LMCA-R: the 25 split models' mean vote share; kNN, SVM, CNN-SVM: the same 25 training splits, each with its CV-chosen PCA dimension, "
        "score averaged over the splits (the models evaluate fitted). LMCA-R shared: LMCA-R cross-validated and fitted "
        "on the same splits using only the feature groups synthetic and real captures share (the groups the "
        "diagnostic below cannot tell apart, chosen from the features alone, never from a real label). "
        f"{_vote_sentence(transfer)} Cells: F1 / ROC AUC of the score (accuracy %); the label-blind answers "
        "(always positive; a coin at the real share of positives) score AUC 0.5."))
    blocks.append(doc.table(transfer.file("transfer.md").read_text(),
                            f"Synthetic to real (transfer artifact {transfer.key})"))
    blocks.append(figures.of(transfer, "figures/transfer.png", keyed=True, caption=
                             "Per affordance: ROC AUC of each method's score on the real captures (top) and F1 "
                             "beside always answering yes (bottom)"))
    if (transfer.path / "transfer_objects.md").exists():
        blocks.append(doc.paragraph(
            "Each real object judged by all its views, as a robot that walked round it would: its score is the mean "
            "of its captures' scores, and F1 / ROC AUC are over the objects (positives and negatives count objects):"))
        blocks.append(doc.table(transfer.file("transfer_objects.md").read_text(),
                                "Synthetic to real, per object (all its views)"))
    blocks.append(doc.heading("Across objects", 3))
    blocks.append(doc.paragraph(
        "Every view of an object shares its labels, so generality is judged per object: F1 (accuracy %) over each "
        "real object's (capture, affordance) answers."))
    blocks.append(doc.table(transfer.file("per_object.md").read_text(), "Per real object"))
    if (transfer.path / "leave_one_object_out.md").exists():
        blocks.append(doc.paragraph(
            "With so few real objects, one of them can move a mean as much as a method change does. Each method's "
            "mean ROC AUC over the affordances, with one real object's captures left out in turn (an affordance "
            "whose only positive or negative object is left out drops from that row's mean):"))
        blocks.append(doc.table(transfer.file("leave_one_object_out.md").read_text(),
                                "Mean AUC with one real object left out"))
    blocks.append(doc.heading("Which feature groups carry the gap", 3))
    blocks.append(doc.paragraph(
        "ROC AUC of an L2 logistic regression telling synthetic from real captures from one feature group at a "
        "time (object-grouped 5-fold CV): 0.5 means the group looks the same in both, 1.0 that it gives every "
        "capture's origin away."))
    blocks.append(figures.of(transfer, "figures/domain_shift.png", keyed=True,
                             caption="Synthetic vs real, one feature group at a time"))
    return blocks


def training_data(outputs_root, train: artifacts.Artifact) -> str:
    """What ``train`` learnt from, in words: "the synthetic data (synth <key>)" or "the captures in <folder>"."""
    dataset = artifacts.dataset_of(outputs_root, train)
    return f"the synthetic data ({dataset})" if dataset.startswith("synth ") else f"the captures in {dataset}"


def _capture_folder(outputs_root, art: artifacts.Artifact) -> str | None:
    """The capture folder ``art`` was made from (its ingest's dataset.json), or None."""
    try:
        ingest = artifacts.upstream(outputs_root, art, "ingest")
        return json.loads((ingest.path / "dataset.json").read_text()).get("root")
    except (AffordlearnError, OSError, ValueError):
        return None


def _provenance(outputs_root, inputs: dict[str, artifacts.Artifact],
                train: artifacts.Artifact) -> tuple[list[doc.Block], dict]:
    chain = provenance_chain(outputs_root, inputs.values())
    chain.sort(key=lambda a: (stage_rank(a.stage), _finished(a)))
    blocks = [doc.heading("6. Provenance: data, configs and artifacts")]
    dataset = _capture_folder(outputs_root, train)  # the training data, never a transfer's real captures
    blocks.append(doc.paragraph(f"Dataset: `{dataset}` ({artifacts.dataset_of(outputs_root, train)})"
                                + "".join(f"; transfer `{t.key}` scored `{artifacts.real_dataset(t)}`" for t in inputs.values()
                                          if t.stage == "transfer")))
    train_keys = {name: art.manifest.get("inputs", {}).get("train", {}).get("key") for name, art in inputs.items()}
    distinct = {k for k in train_keys.values() if k}
    consistent = len(distinct) <= 1
    if consistent:
        blocks.append(doc.paragraph(f"All tables and figures come from one train artifact: `{next(iter(distinct), 'n/a')}`."))
    else:
        blocks.append(doc.paragraph(
            "**Warning: the inputs were built from different train artifacts** "
            + ", ".join(f"{name}: `{key}`" for name, key in train_keys.items())
            + "; rerun the stages in order (or pass inputs.<stage>=<key>) for a consistent report."
        ))
    rows = ["| stage | key | finished | skipped | config |", "|:--|:--|:--|--:|:--|"]
    for art in chain:
        skipped = art.manifest.get("skipped", {}).get("count", 0)
        rows.append(f"| {art.stage} | `{art.key}` | {_finished(art)} | {skipped} | `{_compact(art.config)}` |")
    blocks.append(doc.table("\n".join(rows), "Every artifact behind this report (stage order)"))
    paths = "\n".join(f"{art.stage:<10} {art.path}" for art in chain)
    blocks.append(doc.code(paths))
    versions = next((a.manifest.get("versions") for a in reversed(chain) if a.manifest.get("versions")), {})
    if versions:
        blocks.append(doc.paragraph("Library versions: " + ", ".join(f"{k} {v}" for k, v in versions.items())))
    facts = {"dataset": dataset, "artifacts": {a.stage + ":" + a.key: str(a.path) for a in chain},
             "train_keys": train_keys, "consistent": consistent}
    return blocks, facts


def run(cfg) -> artifacts.Artifact:
    outputs_root = cfg.outputs_root
    # One pinned run: the evaluate artifact (given or latest) names the train artifact, and every
    # other input must come from that same train (given keys of another run are refused).
    evaluate = artifacts.resolve_input(cfg, "evaluate")
    train = artifacts.upstream(outputs_root, evaluate, "train")
    inputs = {"evaluate": evaluate}
    inputs.update({stage: artifacts.resolve_input(cfg, stage, built_from=train) for stage in INPUT_STAGES[1:]})
    # The seed sweep is optional (make paper-tables-seeds); its artifact lists the other seeds' runs.
    seeds = artifacts.resolve_input(cfg, "seeds", required=False)
    transfers = transfers_of(cfg, train)
    inputs.update({("transfer" if i == 0 else f"transfer{i + 1}"): t for i, t in enumerate(transfers)})
    trained_on = training_data(outputs_root, train)

    def build(out: artifacts.Staging) -> None:
        figures = _Figures(out.dir)
        blocks = [doc.paragraph(
            "Reproduction of Hjelm, Ek, Detry and Kragic, *Invariant Feature Mappings for Generalizing Affordance "
            "Understanding Using Regularized Metric Learning*: classification (Table 1), feature selection "
            "(Fig. 3-4), affordance association (Table 2), feature projection (Fig. 5) and, when real labelled captures "
            "were scored, synthetic to real. Provenance at the end."
        )]
        blocks += _classification(inputs["evaluate"])
        blocks += _selection(inputs["select"], figures)
        blocks += _association(inputs["associate"], figures)
        blocks += _projection(inputs["project"], figures)
        blocks += _transfer(transfers, trained_on, figures)
        if seeds is not None:
            blocks += _seed_stability(seeds, figures)
        blocks += _checklist(inputs, seeds, trained_on)
        provenance, facts = _provenance(outputs_root, inputs, train)
        blocks += provenance
        title = str(cfg.report.title)
        (out.dir / "report.md").write_text(doc.render_markdown(title, blocks))
        (out.dir / "report.html").write_text(doc.render_html(title, blocks))
        out.count(figures=figures.count, tables=sum(b.kind == "table" for b in blocks))
        out.note("provenance", facts)
        if not facts["consistent"]:
            out.log.warning("report inputs come from different train artifacts: %s", facts["train_keys"])

    art = artifacts.produce(cfg, "report", config={"report": cfg.report},
                            inputs={**inputs, **({"seeds": seeds} if seeds is not None else {})}, build=build)
    log.info("report (Markdown): %s", art.path / "report.md")
    print((art.path / "report.html").resolve(), flush=True)  # the last line: where the report is
    return art


main = hydra_stage("report", run)
