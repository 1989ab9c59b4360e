"""Whole runs: list the artifacts, lock one run (like ``dvc.lock``), rewrite the README from it.

- :func:`inventory` / :func:`format_inventory`: ``affordlearn list``, every artifact by stage
  with its key, dataset, time, status and what it consumed.
- :func:`run_lock`: ``affordlearn lock`` (the last step of
  ``make paper-tables``, into ``outputs/``; ``make lock`` writes the tracked
  ``paper-tables.lock.json``), one JSON file naming every artifact key behind a report.
- :func:`rewrite_readme`: ``affordlearn readme-tables`` (``make readme-tables``), the tables and
  figures of the README and of the results page beside it (``docs/RESULTS.md``) replaced by those
  of the locked report, between ``<!-- readme-tables:<name> begin -->`` and
  ``<!-- readme-tables:<name> end -->`` markers.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import shutil
import time
from pathlib import Path
from typing import Mapping

from affordlearn import artifacts
from affordlearn.errors import AffordlearnError

LOCK_FORMAT = 1
DEFAULT_LOCK = "paper-tables.lock.json"
#: The README sections ``readme-tables`` can write (``ablation`` needs ``evaluate ablation=true``).
SECTIONS = ("lock", "table1", "table1-average", "paper-comparison", "ablation", "seeds", "table2", "transfer",
            "transfer-average", "figure-select", "figure-project")
#: The page of full tables beside the README (relative to the README's folder), rewritten with it when present.
RESULTS_PAGE = "docs/RESULTS.md"
#: The ``seeds`` section when the locked report has no seeds input (no ``make paper-tables-seeds`` yet).
NO_SEED_SWEEP = ("No seed sweep in the locked run: `make paper-tables-seeds` (after `make paper-tables`) "
                 "puts the averages here as mean \u00b1 sd over seeds, beside the paper's.\n")
NO_TRANSFER = ("No synthetic-to-real table in the locked run: `make paper-tables` scores the model on the "
               "labelled real captures of the Makefile's `REAL_CAPTURES` folder when it exists "
               "(`affordlearn transfer captures=<labelled real folder>`).\n")


def _when(unix: float) -> str:
    return time.strftime("%Y-%m-%d %H:%M:%S", time.gmtime(unix)) if unix else "-"


def inventory(outputs_root: str | Path) -> list[dict]:
    """One row per artifact folder under ``outputs_root``: complete ones and unfinished staging folders."""
    from affordlearn.stages import stage_rank

    root = Path(outputs_root)
    stages = sorted((p.name for p in root.iterdir() if p.is_dir() and not p.name.startswith(".")),
                    key=lambda s: (stage_rank(s), s)) if root.is_dir() else []
    rows = []
    for stage in stages:
        latest = artifacts.find_latest(root, stage)
        for art in sorted(artifacts.complete_artifacts(root, stage, purpose=True), key=artifacts.last_used):
            consumed = ", ".join(f"{ref.get('stage')} {ref.get('key')}" for ref in (art.manifest.get("inputs") or {}).values())
            status = "complete" + (f", {art.manifest['purpose']}" if art.manifest.get("purpose") else "")
            if latest is not None and art.key == latest.key:
                status += ", latest"
            if artifacts.failure(art) is not None:
                status += ", failed (never an input)"
            rows.append({"stage": stage, "key": art.key, "dataset": artifacts.dataset_of(root, art),
                         "finished": _when(float(art.manifest.get("timings", {}).get("finished_unix", 0.0))),
                         "used": _when(artifacts.last_used(art)), "status": status,
                         "skipped": int(art.manifest.get("skipped", {}).get("count", 0)), "inputs": consumed})
        for folder in sorted((root / stage).iterdir()):
            if folder.is_dir() and not folder.name.startswith(".") and artifacts.read_manifest(folder) is None:
                rows.append({"stage": stage, "key": folder.name, "dataset": "-", "finished": "-", "used": "-",
                             "status": "incomplete", "skipped": 0, "inputs": ""})
            elif folder.name.startswith(artifacts.STAGING_PREFIX):
                rows.append({"stage": stage, "key": folder.name, "dataset": "-", "finished": "-", "used": "-",
                             "status": "staging (running or killed)", "skipped": 0, "inputs": ""})
    return rows


def format_inventory(rows: list[dict]) -> str:
    """The rows of :func:`inventory` as an aligned text table (times UTC)."""
    if not rows:
        return "no artifacts"
    columns = ("stage", "key", "dataset", "finished", "used", "status", "skipped", "inputs")
    width = {c: max(len(c), *(len(str(r[c])) for r in rows)) for c in columns}
    lines = ["  ".join(c.ljust(width[c]) for c in columns).rstrip()]
    lines += ["  ".join(str(r[c]).ljust(width[c]) for c in columns).rstrip() for r in rows]
    return "\n".join(lines)


def run_lock(outputs_root: str | Path, report: artifacts.Artifact) -> dict:
    """Every artifact key behind ``report``, by stage, with the dataset, code digests and machine."""
    from affordlearn.stages import stage_rank

    chain = sorted(artifacts.walk_inputs(outputs_root, [report]), key=lambda a: (stage_rank(a.stage), a.key))
    by_stage: dict[str, list[str]] = {}
    for art in chain:
        by_stage.setdefault(art.stage, []).append(art.key)
    keys = {stage: keys[0] if len(keys) == 1 else keys for stage, keys in by_stage.items()}
    digest = hashlib.sha256(json.dumps(keys, sort_keys=True).encode()).hexdigest()[:artifacts.KEY_LENGTH]
    return {
        "format": LOCK_FORMAT,
        "lock": digest,
        "outputs_root": str(outputs_root),
        "report": report.key,
        "dataset": artifacts.dataset_of(outputs_root, report),
        "artifacts": keys,
        "code": {a.stage: (a.manifest.get("code") or {}).get("digest") for a in chain},
        "machine": report.manifest.get("machine", {}),
        "versions": report.manifest.get("versions", {}),
    }


def read_lock(path: str | Path) -> dict:
    path = Path(path)
    try:
        lock = json.loads(path.read_text())
    except FileNotFoundError:
        raise AffordlearnError(f"{path}: no lock file; run `make paper-tables`, then `make lock` (`affordlearn lock file={path}`)") from None
    except (OSError, ValueError) as err:
        raise AffordlearnError(f"{path}: not a readable lock file ({err})") from None
    if not isinstance(lock, dict) or lock.get("format") != LOCK_FORMAT or "report" not in lock:
        raise AffordlearnError(f"{path}: not a lock file of format {LOCK_FORMAT}")
    return lock


# ---- README --------------------------------------------------------------------------------

def _section_pattern(name: str) -> re.Pattern:
    return re.compile(rf"(<!-- readme-tables:{re.escape(name)} begin -->\n)(.*?)(<!-- readme-tables:{re.escape(name)} end -->)",
                      re.DOTALL)


def readme_sections(readme_text: str) -> list[str]:
    """Names of the generated sections the README marks."""
    return re.findall(r"<!-- readme-tables:([\w-]+) begin -->", readme_text)


def _report_inputs(outputs_root: str | Path, report: artifacts.Artifact) -> dict[str, artifacts.Artifact]:
    refs = report.manifest.get("inputs") or {}
    return {name: artifacts.load_reference(outputs_root, ref) for name, ref in refs.items()}


def _copy_figure(source: Path, readme_dir: Path, relative: str) -> str:
    target = readme_dir / relative
    target.parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(source, target)
    return relative


def generated_sections(outputs_root: str | Path, lock: Mapping, readme_dir: Path, figures: Mapping[str, str],
                       wanted: tuple[str, ...] = ("figure-select", "figure-project")) -> dict[str, str]:
    """Text of every section the README can mark, from the locked report's inputs.

    ``figures`` names the affordances shown: ``select`` (one barplot) and ``project`` (a
    comma-separated pair shown side by side).
    """
    report = artifacts.load(outputs_root, "report", str(lock["report"]))
    inputs = _report_inputs(outputs_root, report)
    evaluate, associate, select, project = (inputs.get(s) for s in ("evaluate", "associate", "select", "project"))
    if evaluate is None or associate is None:
        raise AffordlearnError(f"{report.path / artifacts.MANIFEST}: report {report.key} names no evaluate/associate input")
    sections = {
        "lock": (f"Tables and figures below: `make paper-tables` run locked in `{DEFAULT_LOCK}` "
                 f"(lock `{lock['lock']}`, report `{report.key}`, dataset {lock['dataset']}, "
                 f"evaluate `{evaluate.key}`, associate `{associate.key}`), written by `make readme-tables`.\n"),
        "table1": evaluate.file("table1.md").read_text(),
        "table1-average": average_rows(evaluate.file("table1.md").read_text()),
        "paper-comparison": evaluate.file("paper_comparison.md").read_text(),
        "table2": associate.file("table2.md").read_text(),
    }
    if (evaluate.path / "ablation.md").is_file():
        sections["ablation"] = (evaluate.path / "ablation.md").read_text()
    seeds = inputs.get("seeds")
    from affordlearn.analysis.seeds import transfer_spread_text
    sections["seeds"] = NO_SEED_SWEEP if seeds is None else (
        f"Table 1 averages over seeds {', '.join(str(s) for s in seeds.config.get('seeds', []))} "
        f"(seeds artifact `{seeds.key}`; `make paper-tables-seeds`): mean \u00b1 sample sd, range, and the paper's "
        f"value.{transfer_spread_text(seeds)}\n\n" + seeds.file("spread.md").read_text())
    transfers = [art for art in inputs.values() if art.stage == "transfer"]  # one per real dataset
    sections["transfer"] = "\n".join(transfer_section(t) for t in transfers) if transfers else NO_TRANSFER
    sections["transfer-average"] = ("\n".join(transfer_average_section(t) for t in transfers) if transfers
                                    else NO_TRANSFER)
    if select is not None and figures.get("select") and "figure-select" in wanted:
        name = str(figures["select"])
        rel = _copy_figure(select.file(f"figures/{name}.png"), readme_dir, f"docs/img/select_{name}.png")
        sections["figure-select"] = f"![Feature-selection barplot for {name}]({rel})\n"
    if project is not None and figures.get("project") and "figure-project" in wanted:
        names = [n.strip() for n in str(figures["project"]).split(",") if n.strip()]
        rels = [_copy_figure(project.file(f"figures/{n}.png"), readme_dir, f"docs/img/project_{n}.png") for n in names]
        sections["figure-project"] = ("| " + " | ".join(names) + " |\n|" + "---|" * len(names) + "\n| "
                                      + " | ".join(f"![{n} importance]({r})" for n, r in zip(names, rels)) + " |\n")
    return sections


def average_rows(table: str) -> str:
    """A generated Markdown table's header and its **Average** row (the README's headline)."""
    lines = table.splitlines()
    rows = [line for line in lines[2:] if line.startswith("| **Average**")]
    if len(lines) < 2 or not rows:
        raise AffordlearnError(f"a generated table without an Average row:\n{table[:200]}")
    return "\n".join([*lines[:2], *rows]) + "\n"


def _transfer_scope(transfer: artifacts.Artifact) -> str:
    counts = transfer.manifest.get("counts", {})
    dataset = Path(str(transfer.manifest.get("notes", {}).get("captures", "the real captures"))).name
    return (f"Trained on the synthetic data only, scored on {counts.get('captures', '?')} real captures of "
            f"{counts.get('objects', '?')} objects (`{dataset}`; transfer artifact `{transfer.key}`), over the "
            "affordances with a positive and a negative real object.")


def transfer_average_section(transfer: artifacts.Artifact) -> str:
    """The transfer table's Average row, with the sentence saying what it was scored on, and the
    Average row of the same table per object (each object judged by the mean over its views)."""
    text = (_transfer_scope(transfer) + " Cells: mean F1 / ROC AUC (accuracy %) [F1 \u00b1 corrected SE].\n\n"
            + average_rows(transfer.file("transfer.md").read_text()))
    if (transfer.path / "transfer_objects.md").is_file():
        text += ("\nPer object (each real object's score the mean over its views):\n\n"
                 + average_rows(transfer.file("transfer_objects.md").read_text()))
    return text


def transfer_section(transfer: artifacts.Artifact) -> str:
    """The transfer artifact's table with one sentence saying what its cells are."""
    return (_transfer_scope(transfer) + " Cells: F1 / ROC AUC (accuracy %) "
            "[F1 \u00b1 corrected SE over the 25 split models]; an arrow marks a significant difference to LMCA-R "
            "(paired over splits; on the average, Wilcoxon over affordances).\n\n"
            + transfer.file("transfer.md").read_text() + leave_one_object_out_sentence(transfer))


def leave_one_object_out_sentence(transfer: artifacts.Artifact) -> str:
    """How far each method's mean AUC moves with one real object left out (empty for older artifacts).

    From the artifact's CSV at full precision, through the helper that writes the table's range
    row, so the README and the table round the same numbers once.
    """
    from affordlearn import files  # here, not at the top: `affordlearn <command>` starts without pandas
    from affordlearn.evaluation.transfer import TRANSFER_METHODS, leave_one_object_out_ranges

    table = files.read_table(transfer, "leave_one_object_out.csv", optional=True, keep_default_na=False,
                             na_values=["nan"])
    if table is None:
        return ""
    methods = [m for m in TRANSFER_METHODS if f"{m}_auc" in table.columns]
    ranges = leave_one_object_out_ranges(table, methods)
    described = [f"{TRANSFER_METHODS[m]} {r[0]:.3f}-{r[1]:.3f}" for m, r in ranges.items() if r is not None]
    objects = int((table["left_out"] != "none").sum())
    return (f"\nWith each of the {objects} real objects left out in turn, the mean AUC ranges over: "
            + "; ".join(described) + " (`leave_one_object_out.md` in the artifact; the report has the table).\n")


def _relative_images(body: str, root: Path, page: Path) -> str:
    """Image links written relative to the README's folder, made relative to ``page``'s."""
    return re.sub(r"\]\((docs/img/[^)]+)\)",
                  lambda m: "](" + Path(os.path.relpath(root / m.group(1), page.resolve().parent)).as_posix() + ")", body)


def rewrite_readme(readme: str | Path, outputs_root: str | Path, lock: Mapping, figures: Mapping[str, str]) -> list[str]:
    """Replace every marked section of ``readme``, and of the results page beside it when there
    is one (:data:`RESULTS_PAGE`), by the locked run's; returns the names replaced.

    A marked section the run cannot fill is an error naming it (the page would otherwise keep
    numbers of another run). Figures are copied under the README's ``docs/img/``.
    """
    readme = Path(readme)
    root = readme.resolve().parent
    pages = [readme] + [p for p in (root / RESULTS_PAGE,) if p.is_file()]
    texts = {page: page.read_text() for page in pages}
    names = {page: readme_sections(text) for page, text in texts.items()}
    if not names[readme]:
        raise AffordlearnError(f"{readme}: no <!-- readme-tables:<name> begin --> markers")
    for page, marked in names.items():
        unknown = [n for n in marked if n not in SECTIONS]
        if unknown:
            raise AffordlearnError(f"{page}: unknown readme-tables section(s) {', '.join(unknown)} "
                                   f"(known: {', '.join(SECTIONS)})")
    wanted = tuple(dict.fromkeys(n for marked in names.values() for n in marked))
    sections = generated_sections(outputs_root, lock, root, figures, wanted)
    unknown = [n for n in wanted if n not in sections]
    if unknown:
        raise AffordlearnError(f"{readme}: the run of report {lock['report']} has nothing for section(s) "
                               f"{', '.join(unknown)} (known: {', '.join(sorted(sections))})")
    for page, text in texts.items():
        for name in names[page]:
            body = _relative_images(sections[name] if sections[name].endswith("\n") else sections[name] + "\n",
                                    root, page)
            text = _section_pattern(name).sub(lambda m: m.group(1) + body + m.group(3), text)
        page.write_text(text)
    return list(wanted)


# ---- commands --------------------------------------------------------------------------------

def _options(argv: list[str], allowed: Mapping[str, str]) -> dict[str, str]:
    """``key=value`` arguments (no Hydra: these commands read artifacts, they run no stage)."""
    options = dict(allowed)
    for arg in argv:
        key, sep, value = arg.partition("=")
        if not sep or key not in allowed:
            raise AffordlearnError(f"unknown argument '{arg}'; "
                                   f"allowed: {', '.join(f'{k}=<{k}>' for k in allowed)}")
        options[key] = value
    return options


def list_command(argv: list[str]) -> int:
    """``affordlearn list [outputs_root=outputs] [stage=<stage>]``."""
    opts = _options(argv, {"outputs_root": "outputs", "stage": ""})
    rows = [r for r in inventory(opts["outputs_root"]) if not opts["stage"] or r["stage"] == opts["stage"]]
    print(format_inventory(rows))
    return 0


def lock_command(argv: list[str]) -> int:
    """``affordlearn lock [outputs_root=outputs] [report=<key>] [file=<outputs_root>/paper-tables.lock.json]``:
    a run's lock goes beside its artifacts; only ``file=paper-tables.lock.json`` (``make lock``)
    rewrites the tracked one, so running the pipeline leaves the checkout clean."""
    opts = _options(argv, {"outputs_root": "outputs", "report": "", "file": ""})
    root = opts["outputs_root"]
    opts["file"] = opts["file"] or str(Path(root) / DEFAULT_LOCK)
    report = artifacts.load(root, "report", opts["report"]) if opts["report"] else artifacts.find_latest(root, "report")
    if report is None:
        raise AffordlearnError(f"{Path(root) / 'report'}: no complete report artifact; run `affordlearn report` first")
    lock = run_lock(root, report)
    path = Path(opts["file"])
    artifacts.write_json_atomic(path, lock)
    print(f"{path}: lock {lock['lock']} (report {report.key}, dataset {lock['dataset']}, "
          f"{sum(len(v) if isinstance(v, list) else 1 for v in lock['artifacts'].values())} artifacts)")
    print((report.path / "report.html").resolve(), flush=True)  # the last line of make paper-tables: the report
    return 0


def readme_command(argv: list[str]) -> int:
    """``affordlearn readme-tables [lock=paper-tables.lock.json] [readme=README.md] [outputs_root=<lock's>]``."""
    opts = _options(argv, {"lock": DEFAULT_LOCK, "readme": "README.md", "outputs_root": "",
                           "select_figure": "rolling", "project_figures": "drinking,stirring"})
    lock = read_lock(opts["lock"])
    names = rewrite_readme(opts["readme"], opts["outputs_root"] or lock["outputs_root"], lock,
                           {"select": opts["select_figure"], "project": opts["project_figures"]})
    print(f"{opts['readme']}: rewrote {', '.join(names)} from lock {lock['lock']} (report {lock['report']})")
    return 0


COMMANDS = {
    "list": ("list artifacts by stage: key, dataset, time, status and inputs", list_command),
    "lock": ("write the lock file naming every artifact key behind a report", lock_command),
    "readme-tables": ("rewrite the README's tables and figures from the locked run", readme_command),
}
