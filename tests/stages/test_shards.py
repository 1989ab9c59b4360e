"""Sharded extract: a merge identical to the unsharded run, resumed shards, shard boundaries."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time

import pytest
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from affordlearn import artifacts
from affordlearn.errors import AffordlearnError
from affordlearn.launch import JobReport, summary_line
from affordlearn.stages import extract
from affordlearn.stages._common import CONF_DIR, shard_of
from tests.stages.test_features import SMALL_BOOKS, material_folder
from tests.stages.test_segment import rendered_dataset
from tests.test_config_check import assert_one_line, run_cli

#: artifact files that record a run rather than its result
RUN_RECORDS = {"manifest.json", "features.log", "segment.log"}


def artifact_files(art) -> dict[str, bytes]:
    return {p.relative_to(art.path).as_posix(): p.read_bytes() for p in sorted(art.path.rglob("*"))
            if p.is_file() and ".hydra" not in p.parts and p.name not in RUN_RECORDS}


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("shards")
    data = rendered_dataset(tmp / "data")
    base = [f"captures={data}", "n_jobs=1", f"features.material.folder={material_folder(tmp / 'm')}",
            f"features.cnn.model={tmp / 'absent.onnx'}", *SMALL_BOOKS, "features.batch=1", "features.fit_sample=3"]
    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        whole = extract.run(compose("extract", overrides=base + [f"outputs_root={tmp / 'whole'}"]))
        sharded_cfg = compose("extract", overrides=base + [f"outputs_root={tmp / 'sharded'}", "shards=3"])
    merged = extract.run(sharded_cfg)
    return tmp, whole, merged, sharded_cfg, base


def test_merge_of_shards_is_byte_identical_to_the_unsharded_extract(runs):
    _, whole, merged, _, _ = runs
    a, b = artifact_files(whole), artifact_files(merged)
    assert sorted(a) == sorted(b) and "features.npz" in a and any(k.startswith("codes/") for k in a)
    assert [k for k in a if a[k] != b[k]] == []
    seg_whole = artifacts.upstream(whole.path.parents[1], whole, "segment")
    seg_merged = artifacts.upstream(merged.path.parents[1], merged, "segment")
    assert artifact_files(seg_whole) == artifact_files(seg_merged)  # contact sheet re-tiled too
    assert merged.manifest["skipped"]["count"] == whole.manifest["skipped"]["count"]


#: a shard's command line that stalls when it starts describing its captures (its staging folder made):
#: it writes argv[1] and sleeps, so the test can SIGKILL it mid-run at a known point
STALLING_SHARD = """
import pathlib, sys, time
from affordlearn.features import featurise
signal_file, overrides = pathlib.Path(sys.argv[1]), sys.argv[2:]  # the CLI rewrites sys.argv
def stall(*args, **kwargs):
    signal_file.write_text("featurising")
    time.sleep(600)
featurise.describe_one = stall
from affordlearn.cli import main
main(["extract", *overrides])
"""


def test_a_shard_killed_mid_run_is_redone_alone_on_rerun(runs):
    tmp, _, merged, cfg, base = runs
    outputs = tmp / "sharded"
    shards = [artifacts.load(outputs, "features", ref["key"])
              for name, ref in sorted(merged.manifest["inputs"].items()) if name.startswith("shard")]
    assert len(shards) == 3
    finished = {a.key: (a.manifest["timings"]["finished_unix"], (a.path / "manifest.json").stat().st_mtime_ns)
                for a in shards}
    victim = shards[1]
    # shard 1 as the sweep ran it, but never finished: its process is SIGKILLed while featurising
    shutil.move(victim.path, tmp / "victim-before")
    for folder in [merged.path, *(p for p in (outputs / "segment").iterdir() if (p / "manifest.json").is_file()
                                  and "merged" in json.loads((p / "manifest.json").read_text())["config"])]:
        shutil.move(folder, tmp / f"merge-before-{folder.parent.name}")
    signal_file = tmp / "featurising"
    job = subprocess.Popen([sys.executable, "-c", STALLING_SHARD, str(signal_file), *base,
                            f"outputs_root={outputs}", "shards=3", "shard=1"],
                           stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 300
        while not signal_file.exists() and job.poll() is None and time.monotonic() < deadline:
            time.sleep(0.1)
        assert signal_file.exists(), job.stderr.read() if job.poll() is not None else "shard never stalled"
        os.kill(job.pid, signal.SIGKILL)
        assert job.wait(timeout=60) == -signal.SIGKILL
    finally:
        if job.poll() is None:
            job.kill()
        job.stderr.close()
    staged = list((outputs / "features").glob(f".staging-{victim.key}-{job.pid}"))
    assert len(staged) == 1 and not (outputs / "features" / victim.key).exists()  # died mid-run

    again = extract.run(cfg)
    assert artifact_files(again) == artifact_files(merged)
    after = {a.key: artifacts.load(outputs, "features", a.key) for a in shards}
    for key, (unix, mtime) in finished.items():
        untouched = (after[key].manifest["timings"]["finished_unix"] == unix
                     and (after[key].path / "manifest.json").stat().st_mtime_ns == mtime)
        assert untouched == (key != victim.key), key  # the two finished shards reused, the killed one redone
    assert artifact_files(after[victim.key]) == artifact_files(artifacts.Artifact(
        "features", victim.key, tmp / "victim-before", victim.manifest))
    assert not staged[0].exists()  # the dead run's folder is cleaned


def test_shards_are_cut_at_batch_multiples_and_cover_every_row():
    def cut(n, shards, batch):
        cfg = OmegaConf.create({"shards": shards, "features": {"batch": batch}})
        return [shard_of(OmegaConf.merge(cfg, {"shard": i}), n)["rows"] for i in range(shards)]

    assert cut(10, 3, 2) == [[0, 2], [2, 6], [6, 10]]
    assert cut(2000, 4, 64) == [[0, 512], [512, 1024], [1024, 1536], [1536, 2000]]
    for n, shards, batch in ((7, 7, 1), (1000, 3, 64), (65, 2, 64)):
        rows = cut(n, shards, batch)
        assert rows[0][0] == 0 and rows[-1][1] == n and all(a[1] == b[0] for a, b in zip(rows, rows[1:]))
        assert all(r[0] % batch == 0 for r in rows)
    with pytest.raises(AffordlearnError, match="make only 2 batches"):
        cut(100, 3, 64)
    with pytest.raises(AffordlearnError, match="need 0 <= shard < shards"):
        shard_of(OmegaConf.create({"shard": 4, "shards": 4, "features": {"batch": 1}}), 10)


def test_sweep_summary_prints_one_line_per_job_and_fails_on_a_failed_job(tmp_path, capsys):
    for num, status in ((0, "ok"), (1, "error")):
        (tmp_path / str(num)).mkdir()
        record = {"num": num, "overrides": [f"shard={num}", "shards=2"], "seconds": 1.5, "status": status,
                  "stage": "features", "artifact": f"/o/features/k{num}", "counts": {"captures": 7},
                  "error": "x.png: truncated PNG", "log": f"/s/.submitit/{num}_0_log.out"}
        (tmp_path / str(num) / "job.json").write_text(json.dumps(record))
    config = OmegaConf.create({"hydra": {"sweep": {"dir": str(tmp_path)}}})
    with pytest.raises(SystemExit) as exit_:
        JobReport().on_multirun_end(config)
    assert exit_.value.code == 2
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("affordlearn: sweep finished: 1 of 2 jobs ok")
    assert out[1] == "  every job: shards=2"
    assert out[2] == "  #0 shard=0: ok in 1.5 s: features /o/features/k0 (7 captures); log /s/.submitit/0_0_log.out"
    assert out[3].startswith("  #1 shard=1: FAILED in 1.5 s: x.png: truncated PNG;")
    assert summary_line({"num": 3, "status": "ok"}) == "#3 (no overrides): ok in 0.0 s:  ; log n/a"


BAD_SHARDS = [
    (["shard=4", "shards=4"], "shard=4: must be below shards=4"),
    (["shards=0"], "shards=0: must be an integer >= 1"),
    (["shard=abc", "shards=2"], "shard=abc: must be an integer >= 0 or null"),
]


@pytest.mark.parametrize("overrides, expected", BAD_SHARDS, ids=[" ".join(c[0]) for c in BAD_SHARDS])
def test_bad_shard_values_are_one_line_before_any_work(capsys, tmp_path, tiny_dataset, overrides, expected):
    code, err = run_cli(capsys, "extract", f"captures={tiny_dataset}", f"outputs_root={tmp_path / 'out'}", *overrides)
    assert_one_line(code, err, "affordlearn extract: error:", expected)
    assert not (tmp_path / "out").exists()  # not even ingest ran


def test_more_shards_than_batches_is_one_line_before_the_models_are_fitted(capsys, tmp_path, tiny_dataset):
    code, err = run_cli(capsys, "extract", f"captures={tiny_dataset}", f"outputs_root={tmp_path}",
                        "shards=3", "features.batch=2")
    assert_one_line(code, err, "shards=3: 4 captures make only 2 batches of features.batch=2")
    assert (tmp_path / "ingest").is_dir() and not (tmp_path / "feature_models").exists()
