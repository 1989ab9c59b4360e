"""`affordlearn report` over the fake pipeline plus real select/associate/project artifacts."""

from __future__ import annotations

import base64
import re

import pandas as pd
import pytest

import _analysis_fakes as fakes  # noqa: E402

from affordlearn.errors import AffordlearnError  # noqa: E402
from affordlearn.stages import associate, project, report, select  # noqa: E402


@pytest.fixture(scope="module")
def pipeline(tmp_path_factory):
    pipe = fakes.make_pipeline(tmp_path_factory.mktemp("report"))
    outputs = pipe["outputs"]
    pipe["select"] = select.run(fakes.compose("select", outputs, ["select.formats=[png]"]))
    pipe["associate"] = associate.run(fakes.compose("associate", outputs))
    pipe["project"] = project.run(fakes.compose("project", outputs, ["project.objects_per_affordance=3"]))
    return pipe


@pytest.fixture(scope="module")
def artifact(pipeline):
    return report.run(fakes.compose("report", pipeline["outputs"]))


def test_prints_the_report_path_last(pipeline, capsys):
    art = report.run(fakes.compose("report", pipeline["outputs"]))
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[-1] == str((art.path / "report.html").resolve())


def test_markdown_has_every_table_and_figure(pipeline, artifact):
    md = artifact.file("report.md").read_text()
    assert "Table 1" in md and "| Rolling (3,7) |" in md
    assert "| **Rolling** | Tool (" in md  # Table 2
    images = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md)
    # overview, barplots, heatmap, projections, and the lift plot (stirring is bound to its handle)
    expected = 1 + len(fakes.TRAINED) + 1 + len(fakes.TRAINED) + 1
    assert len(images) == expected
    for rel in images:
        assert (artifact.path / rel).stat().st_size > 500


def test_html_is_self_contained(artifact):
    page = artifact.file("report.html").read_text()
    assert page.startswith("<!DOCTYPE html>")
    assert "<b>0.70 (80.0)</b>" in page  # bold from Table 1's Markdown
    sources = re.findall(r'<img [^>]*src="([^"]+)"', page)
    assert len(sources) == 3 + 2 * len(fakes.TRAINED)  # + the lift plot
    assert all(s.startswith("data:image/png;base64,") for s in sources)
    assert base64.b64decode(sources[0].split(",", 1)[1])[:8] == b"\x89PNG\r\n\x1a\n"
    assert not re.search(r'(src|href)="(?!data:|#|https?:)', page)  # nothing refers to a local file


def test_provenance_names_dataset_and_every_artifact(pipeline, artifact):
    md = artifact.file("report.md").read_text()
    assert str(pipeline["outputs"].parent / "dataset") in md
    for stage in ("ingest", "segment", "features", "train", "evaluate", "select", "associate", "project"):
        assert f"| {stage} | `{pipeline[stage].key}` |" in md
    assert "one train artifact" in md
    assert artifact.manifest["notes"]["provenance"]["consistent"] is True


def test_synthetic_to_real_section(pipeline, artifact, tmp_path):
    from affordlearn import artifacts
    from affordlearn.analysis.figures import domain_shift_bars
    from affordlearn.stages._analysis import save_figure

    md = artifact.file("report.md").read_text()
    assert "## 5. Synthetic to real" in md and "Not run: no transfer artifact" in md

    def build(out):
        (out.dir / "transfer.md").write_text("| Affordance | LMCA-R |\n|:--|--:|\n| Tool (5, 5) | 0.91 / 0.97 (90) |\n"
                                                "| **Average** | 0.91 / 0.97 (90) |\n")
        (out.dir / "per_object.md").write_text("| Object | LMCA-R |\n|:--|--:|\n| Saw (14, 5) | 0.80 (88) |\n")
        (out.dir / "transfer_objects.md").write_text("| Affordance (pos, neg objects) | LMCA-R |\n|:--|--:|\n"
                                                     "| Tool (1, 1) | 1.00 / 1.00 (100) |\n"
                                                     "| **Average** | 0.95 / 0.99 (95) |\n")
        (out.dir / "leave_one_object_out.md").write_text("| Left out | LMCA-R |\n|:--|--:|\n| Saw (2) | 0.812 |\n")
        (out.dir / "leave_one_object_out.csv").write_text("left_out,affordances,lmca_auc\nnone,2,0.8\n"
                                                          "Saw,2,0.812\nMug,1,0.75\n")
        for name in ("transfer", "domain_shift"):
            save_figure(domain_shift_bars(["hog", "volume"], [0.9, 0.6]), out.dir / "figures" / name, ("png",))
        out.count(captures=10, objects=2, affordances=1)

    # purpose= keeps it from being the latest transfer artifact of the other tests
    transfer = artifacts.produce({"outputs_root": str(pipeline["outputs"]), "purpose": "test"}, "transfer",
                                 config={"fake": True}, inputs={"train": pipeline["train"]}, build=build)
    with_transfer = report.run(fakes.compose("report", pipeline["outputs"], [f"inputs.transfer={transfer.key}"]))
    md = with_transfer.file("report.md").read_text()
    assert "| Tool (5, 5) | 0.91 / 0.97 (90) |" in md and "| Saw (14, 5) | 0.80 (88) |" in md
    assert "| Saw (2) | 0.812 |" in md and "one real object's captures left out" in md
    assert "10 real captures of 2 objects" in md
    assert len(re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md)) == 2 + len(re.findall(r"!\[[^\]]*\]\(([^)]+)\)",
                                                                         artifact.file("report.md").read_text()))
    assert f"| transfer | `{transfer.key}` |" in md  # in the provenance table
    # readme-tables' transfer section is that table, said to be of those captures
    from affordlearn import runs

    sections = runs.generated_sections(pipeline["outputs"], {"report": with_transfer.key, "lock": "x", "dataset": "d"},
                                       tmp_path, {}, wanted=())
    assert transfer.file("transfer.md").read_text() in sections["transfer"]
    # the README's headline: the same table's header and Average row only
    table = transfer.file("transfer.md").read_text().splitlines()
    average = sections["transfer-average"]
    assert "\n".join([*table[:2], next(line for line in table if line.startswith("| **Average**"))]) in average
    # and beside it the same table per object (each object's score the mean over its views)
    assert average.endswith("Per object (each real object's score the mean over its views):\n\n"
                            "| Affordance (pos, neg objects) | LMCA-R |\n|:--|--:|\n| **Average** | 0.95 / 0.99 (95) |\n")
    assert "| Tool (1, 1) | 1.00 / 1.00 (100) |" in md and "judged by all its views" in md
    assert "10 real captures of 2 objects" in sections["transfer-average"]
    # then how far one object moves the mean: the range over the objects left out, not the "none" row
    assert sections["transfer"].endswith("With each of the 2 real objects left out in turn, the mean AUC ranges "
                                         "over: LMCA-R 0.750-0.812 (`leave_one_object_out.md` in the artifact; "
                                         "the report has the table).\n")
    assert "10 real captures of 2 objects" in sections["transfer"] and transfer.key in sections["transfer"]


def test_missing_input_is_a_one_line_error(tmp_path):
    pipe = fakes.make_pipeline(tmp_path)
    with pytest.raises(AffordlearnError, match="no complete select artifact"):
        report.run(fakes.compose("report", pipe["outputs"]))


def test_cli_with_no_arguments_prints_the_path_last(pipeline, artifact):
    from tests.conftest import affordlearn

    root = pipeline["outputs"].parent
    done = affordlearn("report", cwd=root)
    assert done.returncode == 0, done.stderr
    last = done.stdout.strip().splitlines()[-1]
    assert last == str((artifact.path / "report.html").resolve())
    assert "reusing complete artifact" in done.stderr


def test_claims_checklist_says_what_it_could_not_measure(artifact):
    md = artifact.file("report.md").read_text()
    start = md.index("## Claims checklist")
    checklist = md[start:md.index("\n## ", start + 1)]
    rows = [line for line in checklist.splitlines() if line.startswith("| ") and "verdict" not in line]
    # best average, kept share, d=3, Table 2 under kl and symmetric_kl, two group emphases, three lifts
    assert len(rows) == 10
    # the fake Table 1 has no tests and no ablation: said so, not guessed
    assert rows[0].endswith("| **not measured** |") and rows[2].endswith("| **not measured** |")
    assert "Table 2 neighbours" in rows[3] and "under kl" in rows[3] and "under symmetric_kl" in rows[4]
    # rolling weighs FPFH most in the fakes: its emphasis holds
    assert "Rolling emphasises FPFH" in rows[5] and rows[5].endswith("| **holds** |")
    assert "Does Table 2 depend on the divergence?" in md


def expected_dataset(pipeline) -> str:
    """The fakes' dataset as the lock and `list` name it: their synth artifact (it has part labels), else the folder."""
    synth = pipeline.get("synth")
    return f"synth {synth.key}" if synth is not None else str(pipeline["outputs"].parent / "dataset")


def test_lock_names_every_artifact_and_readme_tables_come_from_it(pipeline, artifact, tmp_path, capsys, monkeypatch):
    from affordlearn import cli, runs

    outputs = pipeline["outputs"]
    lock_file = tmp_path / "paper-tables.lock.json"
    capsys.readouterr()
    assert cli.main(["lock", f"outputs_root={outputs}", f"file={lock_file}"]) == 0
    # make paper-tables ends with the lock: its last line says where the report is
    assert capsys.readouterr().out.strip().splitlines()[-1] == str((artifact.path / "report.html").resolve())
    lock = runs.read_lock(lock_file)
    assert lock["report"] == artifact.key
    # without file=, a run's lock goes beside its artifacts, never into the checkout (make lock does that)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    assert cli.main(["lock", f"outputs_root={outputs}"]) == 0
    assert runs.read_lock(outputs / "paper-tables.lock.json") == lock and not list(elsewhere.iterdir())
    for stage in ("ingest", "segment", "features", "train", "evaluate", "select", "associate", "project"):
        assert lock["artifacts"][stage] == pipeline[stage].key, stage
    assert lock["dataset"] == expected_dataset(pipeline)
    readme = tmp_path / "README.md"
    sections = ("lock", "table1", "table1-average", "paper-comparison", "ablation", "seeds", "table2", "transfer",
                "transfer-average", "figure-select", "figure-project")
    results = tmp_path / "docs" / "RESULTS.md"  # the page of full tables beside the README, rewritten with it
    results.parent.mkdir()
    results.write_text("<!-- readme-tables:table1 begin -->\nstale\n<!-- readme-tables:table1 end -->\n"
                       "<!-- readme-tables:figure-select begin -->\nstale\n<!-- readme-tables:figure-select end -->\n")
    readme.write_text("# Title\n\n" + "".join(
        f"before {name}\n<!-- readme-tables:{name} begin -->\nstale numbers\n<!-- readme-tables:{name} end -->\n\n"
        for name in sections))
    assert cli.main(["readme-tables", f"lock={lock_file}", f"readme={readme}",
                     "select_figure=rolling", "project_figures=rolling,tool"]) == 0
    text = readme.read_text()
    assert "stale numbers" not in text and text.count("before ") == len(sections)
    assert pipeline["evaluate"].file("table1.md").read_text() in text
    table1 = pipeline["evaluate"].file("table1.md").read_text().splitlines()
    average = "\n".join([*table1[:2], next(line for line in table1 if line.startswith("| **Average**"))]) + "\n"
    assert ("<!-- readme-tables:table1-average begin -->\n" + average
            + "<!-- readme-tables:table1-average end -->") in text
    page = results.read_text()
    assert "stale" not in page and pipeline["evaluate"].file("table1.md").read_text() in page
    assert "](img/select_rolling.png)" in page  # relative to docs/, the same copy as the README's
    assert pipeline["associate"].file("table2.md").read_text() in text
    assert f"lock `{lock['lock']}`" in text and f"report `{artifact.key}`" in text
    assert runs.NO_SEED_SWEEP in text  # no `make paper-tables-seeds` behind this lock: said so
    assert runs.NO_TRANSFER in text  # nor a transfer run
    for figure in ("docs/img/select_rolling.png", "docs/img/project_rolling.png", "docs/img/project_tool.png"):
        assert f"]({figure})" in text
        assert (tmp_path / figure).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # Rerunning changes nothing; a section the run cannot fill is one line naming it, exit 2.
    assert cli.main(["readme-tables", f"lock={lock_file}", f"readme={readme}", "project_figures=rolling,tool"]) == 0
    assert readme.read_text() == text
    readme.write_text(text + "<!-- readme-tables:table9 begin -->\n<!-- readme-tables:table9 end -->\n")
    capsys.readouterr()
    assert cli.main(["readme-tables", f"lock={lock_file}", f"readme={readme}"]) == 2
    err = capsys.readouterr().err
    assert "table9" in err and len(err.strip().splitlines()) == 1
    assert cli.main(["readme-tables", f"lock={tmp_path / 'absent.json'}"]) == 2


def test_list_shows_every_artifact_with_dataset_and_inputs(pipeline, artifact, capsys):
    from affordlearn import cli

    capsys.readouterr()
    assert cli.main(["list", f"outputs_root={pipeline['outputs']}"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split()[:6] == ["stage", "key", "dataset", "finished", "used", "status"]
    row = {line.split()[0] + ":" + line.split()[1]: line for line in lines[1:]}
    dataset = expected_dataset(pipeline)
    for stage in ("ingest", "features", "train", "evaluate", "report"):
        line = row[f"{stage}:{pipeline[stage].key if stage != 'report' else artifact.key}"]
        assert dataset in line and "complete" in line
    assert f"features {pipeline['features'].key}" in row[f"train:{pipeline['train'].key}"]


def test_report_refuses_inputs_of_another_train(pipeline):
    from affordlearn import artifacts

    other_train = artifacts.produce({"outputs_root": str(pipeline["outputs"])}, "train", config={"fake": 2},
                                    inputs={"features": pipeline["features"]}, build=lambda out: None)
    other = artifacts.produce({"outputs_root": str(pipeline["outputs"])}, "select", config={"fake": 2},
                              inputs={"train": other_train}, build=lambda out: None)
    with pytest.raises(AffordlearnError, match="mixed inputs"):
        report.run(fakes.compose("report", pipeline["outputs"], [f"inputs.select={other.key}"]))


def test_after_a_seed_sweep_the_lock_names_it_and_readme_tables_write_its_spread(pipeline, tmp_path):
    """`make paper-tables-seeds` (seeds, report, lock) on a copy of the fake run plus a fake seed-1 run."""
    import shutil

    from affordlearn import cli, runs
    from affordlearn.stages import seeds
    from tests.stages.test_seeds import _fake_run

    outputs = tmp_path / "outputs"
    shutil.copytree(pipeline["outputs"], outputs)
    # the fakes' train records no seed: seed 0's Table 1 comes from its own root, as seed 1's does
    _fake_run(outputs / "seeds" / "0", 0, 0.70, 0.60, 30.0)
    _fake_run(outputs / "seeds" / "1", 1, 0.61, 0.55, 41.0)
    sweep = seeds.run(fakes.compose("seeds", outputs, ["seeds.extra=[1]"]))
    again = report.run(fakes.compose("report", outputs))
    assert again.manifest["inputs"]["seeds"]["key"] == sweep.key
    lock_file = tmp_path / "paper-tables.lock.json"
    assert cli.main(["lock", f"outputs_root={outputs}", f"file={lock_file}"]) == 0
    lock = runs.read_lock(lock_file)
    assert lock["report"] == again.key and lock["artifacts"]["seeds"] == sweep.key
    readme = tmp_path / "README.md"
    readme.write_text("<!-- readme-tables:seeds begin -->\nstale\n<!-- readme-tables:seeds end -->\n")
    assert cli.main(["readme-tables", f"lock={lock_file}", f"readme={readme}"]) == 0
    text = readme.read_text()
    spread = sweep.file("spread.md").read_text()
    assert spread in text and f"seeds artifact `{sweep.key}`" in text and "stale" not in text
    lmca = next(line for line in spread.splitlines() if line.startswith("| lmca_f1 |"))
    per_seed = pd.read_csv(sweep.file("seeds.csv")).set_index("seed")["lmca_f1"]
    assert per_seed.tolist() == [0.70, 0.61] and f"{per_seed.mean():.3f} \u00b1 {per_seed.std(ddof=1):.3f}" in lmca
    assert lmca.endswith("| 0.70 |")  # the paper's average LMCA-R F1 beside it


def test_one_synthetic_to_real_section_per_real_dataset_each_named(pipeline, tmp_path):
    """Transfers of the report's train on two real folders (and a second setting on one of them)."""
    import shutil

    from affordlearn import artifacts, runs
    from affordlearn.analysis.figures import domain_shift_bars
    from affordlearn.stages._analysis import save_figure

    outputs = tmp_path / "outputs"
    shutil.copytree(pipeline["outputs"], outputs)
    cfg = {"outputs_root": str(outputs)}
    train = artifacts.load(outputs, "train", pipeline["train"].key)

    def transfer_on(folder: str, config: dict) -> artifacts.Artifact:
        ingest = artifacts.produce(cfg, "ingest", config={"captures": folder},
                                   build=lambda out: (out.dir / "dataset.json").write_text(f'{{"root": "{folder}"}}'))
        real = artifacts.produce(cfg, "features", config={"real": folder}, inputs={"ingest": ingest}, build=lambda out: None)

        def build(out):
            (out.dir / "transfer.md").write_text(f"| Affordance | LMCA-R |\n|:--|--:|\n| Tool ({folder}) | 0.5 |\n| **Average** | 0.5 |\n")
            (out.dir / "per_object.md").write_text("| Object | LMCA-R |\n|:--|--:|\n| Saw | 0.80 (88) |\n")
            for name in ("transfer", "domain_shift"):
                save_figure(domain_shift_bars(["hog"], [0.9]), out.dir / "figures" / name, ("png",))
            out.count(captures=4, objects=2, affordances=1)

        return artifacts.produce(cfg, "transfer", config=config, inputs={"train": train, "features": real}, build=build)

    default = {k: v for k, v in artifacts.effective_config(artifacts.stage_defaults("transfer")).items()
               if k in ("methods", "lmca_shared")}
    doa = transfer_on("/data/doa-rgbd", default)
    cornell = transfer_on("/data/cornell-rgbd", default)
    experiment = {**default, "lmca_shared": {**default["lmca_shared"], "cnn_components": 32}}
    transfer_on("/data/doa-rgbd", experiment)  # an experiment on doa-rgbd: not the default one
    art = report.run(fakes.compose("report", outputs))
    md = art.file("report.md").read_text()
    assert md.index("## 5. Synthetic to real: cornell-rgbd") < md.index("## 5. Synthetic to real: doa-rgbd")
    assert "| Tool (/data/doa-rgbd) | 0.5 |" in md and "| Tool (/data/cornell-rgbd) | 0.5 |" in md
    assert "scored on 4 real captures of 2 objects (/data/doa-rgbd)" in md
    assert {art.manifest["inputs"][n]["key"] for n in ("transfer", "transfer2")} == {doa.key, cornell.key}
    for transfer in (doa, cornell):  # each one's figures, side by side
        assert (art.path / "figures" / "transfer" / transfer.key / "transfer.png").is_file()
    sections = runs.generated_sections(outputs, {"report": art.key, "lock": "x", "dataset": "d"}, tmp_path, {}, wanted=())
    assert "| Tool (/data/doa-rgbd) | 0.5 |" in sections["transfer"] and "cornell-rgbd" in sections["transfer"]
    # the README's headline: each real dataset's Average row, in the report's order
    average = sections["transfer-average"]
    assert average.count("| **Average** | 0.5 |") == 2 and "Tool" not in average
    assert average.index(cornell.key) < average.index(doa.key)
