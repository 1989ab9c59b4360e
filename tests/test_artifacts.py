"""The artifact store: keys, reuse, atomic completion, input resolution."""

from __future__ import annotations

import json

import pytest

from affordlearn import artifacts
from affordlearn.errors import AffordlearnError


def _cfg(root, **kw):
    return {"outputs_root": str(root), "force": False, "on_error": "skip", **kw}


def test_key_ignores_runtime_keys_and_depends_on_config_and_inputs(tmp_path):
    base = artifacts.compute_key("s", {"a": 1, "n_jobs": 1, "force": False}, {})
    assert base == artifacts.compute_key("s", {"a": 1, "n_jobs": 8, "force": True}, {})
    assert base != artifacts.compute_key("s", {"a": 2}, {})
    assert base != artifacts.compute_key("t", {"a": 1}, {})
    fake = artifacts.Artifact("up", "abc", tmp_path, {})
    fake2 = artifacts.Artifact("up", "abd", tmp_path, {})
    assert artifacts.compute_key("s", {"a": 1}, {"up": fake}) != artifacts.compute_key("s", {"a": 1}, {"up": fake2})
    assert len(base) == artifacts.KEY_LENGTH


def test_produce_writes_manifest_with_hashes_and_reuses(tmp_path):
    calls = []

    def build(out):
        calls.append(1)
        (out.dir / "x.txt").write_text("hello")
        out.skip("item1", "bad thing")
        out.note("how", "like this")

    a = artifacts.produce(_cfg(tmp_path), "demo", config={"p": 1}, build=build)
    assert a.path == tmp_path / "demo" / a.key
    m = json.loads((a.path / "manifest.json").read_text())
    assert m["status"] == "complete" and m["stage"] == "demo" and m["key"] == a.key
    assert m["files"]["x.txt"]["sha256"] == artifacts.sha256_file(a.path / "x.txt")
    assert m["skipped"]["count"] == 1 and m["skipped"]["by_reason"] == {"bad thing": 1}
    assert m["notes"]["how"] == "like this"
    assert "numpy" in m["versions"] or "python" in m["versions"]
    b = artifacts.produce(_cfg(tmp_path), "demo", config={"p": 1}, build=build)
    assert b.key == a.key and len(calls) == 1  # reused, not rebuilt
    c = artifacts.produce(_cfg(tmp_path, force=True), "demo", config={"p": 1}, build=build)
    assert c.key == a.key and len(calls) == 2
    assert (c.path / "x.txt").read_text() == "hello"
    assert not list((tmp_path / "demo").glob(".staging-*"))


def test_failed_build_leaves_nothing(tmp_path):
    def build(out):
        (out.dir / "half.txt").write_text("half")
        raise AffordlearnError("boom")

    with pytest.raises(AffordlearnError):
        artifacts.produce(_cfg(tmp_path), "demo", config={}, build=build)
    assert artifacts.find_latest(tmp_path, "demo") is None
    assert list((tmp_path / "demo").iterdir()) == []


def test_on_error_fail_turns_skip_into_error(tmp_path):
    def build(out):
        out.skip("Mug001", "depth image is 8-bit")

    with pytest.raises(AffordlearnError, match="Mug001: depth image is 8-bit"):
        artifacts.produce(_cfg(tmp_path, on_error="fail"), "demo", config={}, build=build)


def test_resolve_input_latest_and_explicit(tmp_path):
    a = artifacts.produce(_cfg(tmp_path), "up", config={"v": 1}, build=lambda o: None)
    b = artifacts.produce(_cfg(tmp_path), "up", config={"v": 2}, build=lambda o: None)
    assert artifacts.resolve_input(_cfg(tmp_path), "up").key == b.key
    assert artifacts.resolve_input(_cfg(tmp_path, inputs={"up": a.key}), "up").key == a.key
    with pytest.raises(AffordlearnError, match="no complete up artifact with key nope"):
        artifacts.resolve_input(_cfg(tmp_path, inputs={"up": "nope"}), "up")
    with pytest.raises(AffordlearnError, match="run `affordlearn other` first"):
        artifacts.resolve_input(_cfg(tmp_path), "other")


def test_incomplete_folder_is_not_taken_for_complete(tmp_path):
    folder = tmp_path / "up" / "deadbeef0000"
    folder.mkdir(parents=True)
    (folder / "manifest.json").write_text('{"status": "running"}')
    assert artifacts.find_latest(tmp_path, "up") is None
    (folder / "manifest.json").write_text('{"status": "compl')  # torn write
    assert artifacts.find_latest(tmp_path, "up") is None


def test_artifacts_made_for_predict_are_never_the_latest(tmp_path):
    labelled = artifacts.produce(_cfg(tmp_path), "features", config={"p": 1},
                                 build=lambda out: (out.dir / "x").write_text("train"))
    for_predict = artifacts.produce(_cfg(tmp_path, purpose="predict"), "features", config={"p": 1},
                                    build=lambda out: (out.dir / "x").write_text("new"))
    assert for_predict.key != labelled.key  # same config, different purpose: a separate artifact
    assert for_predict.manifest["purpose"] == "predict" and "purpose" not in labelled.manifest
    assert artifacts.find_latest(tmp_path, "features").key == labelled.key
    assert artifacts.resolve_input(_cfg(tmp_path), "features").key == labelled.key
    # asked for by key, it is still found
    assert artifacts.resolve_input(_cfg(tmp_path, inputs={"features": for_predict.key}), "features").key \
        == for_predict.key
    only = tmp_path / "other"
    artifacts.produce(_cfg(only, purpose="predict"), "features", config={}, build=lambda out: None)
    with pytest.raises(AffordlearnError, match="no complete features artifact"):
        artifacts.resolve_input(_cfg(only), "features")
