"""The dispatcher: stage list, unknown stage, running a stage (as a process) and a multirun through it."""

from __future__ import annotations

import subprocess
import sys

from affordlearn.cli import main
from affordlearn.stages import STAGES
from tests.conftest import affordlearn


def test_no_arguments_lists_every_stage(capsys):
    assert main([]) == 0
    out = capsys.readouterr().out
    for name, desc in STAGES.items():
        assert name in out and desc in out


def test_unknown_stage_is_one_line_listing_valid_ones(capsys):
    assert main(["trian"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err
    assert "unknown stage 'trian'" in err and "train" in err and "ingest" in err


def _run(args, cwd):
    return subprocess.run([sys.executable, "-m", "affordlearn", *args], cwd=cwd,
                          capture_output=True, text=True, timeout=120)


def test_stage_runs_through_cli_and_bad_folder_is_one_line(tmp_path, tiny_dataset):
    ok = _run(["ingest", f"captures={tiny_dataset}", f"outputs_root={tmp_path / 'out'}"], tmp_path)
    assert ok.returncode == 0, ok.stderr
    assert list((tmp_path / "out" / "ingest").glob("*/manifest.json"))
    # nothing Hydra-timestamped outside the artifact
    assert not (tmp_path / "outputs").exists() and not (tmp_path / ".hydra").exists()
    bad = affordlearn("ingest", f"captures={tmp_path / 'nope'}", f"outputs_root={tmp_path / 'out'}", cwd=tmp_path)
    assert bad.returncode == 2
    assert "Traceback" not in bad.stderr
    lines = [l for l in bad.stderr.splitlines() if "error" in l]
    assert len(lines) == 1 and "nope" in lines[0] and "not found" in lines[0]


def test_multirun_through_cli(tmp_path, tiny_dataset):
    r = affordlearn("ingest", "-m", f"captures={tiny_dataset}", f"outputs_root={tmp_path / 'out'}",
                    "ingest.require_labels=true,false", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    # two configs -> two artifacts
    assert len(list((tmp_path / "out" / "ingest").glob("*/manifest.json"))) == 2
