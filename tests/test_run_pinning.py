"""Code-aware keys, "latest" = most recently built or reused, pinned multi-input resolution."""

from __future__ import annotations

import re
import shutil
import time

import pytest

from affordlearn import artifacts
from affordlearn.errors import AffordlearnError

CHAIN = ("synth", "ingest", "segment", "features", "train", "evaluate", "select", "associate", "project", "report")


def _cfg(root, **kw):
    return {"outputs_root": str(root), "force": False, "on_error": "skip", **kw}


def _chain_keys(package_root, tmp_path):
    """Keys of the default pipeline, each stage fed the previous stage's artifact."""
    keys, previous = {}, None
    for stage in CHAIN:
        inputs = {} if previous is None else {previous.stage: previous}
        keys[stage] = artifacts.compute_key(stage, {"seed": 0}, inputs, package_root=package_root)
        previous = artifacts.Artifact(stage, keys[stage], tmp_path, {})
    return keys


def test_editing_a_features_function_changes_features_and_downstream_keys_only(tmp_path):
    copy = tmp_path / "affordlearn"
    shutil.copytree(artifacts.PACKAGE_ROOT, copy, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    before = _chain_keys(copy, tmp_path)
    assert before == _chain_keys(artifacts.PACKAGE_ROOT, tmp_path)  # the copy hashes like the original
    fpfh = copy / "features" / "fpfh.py"
    source = fpfh.read_text()
    edited = source.replace("    desc[~np.isfinite(desc)] = 0.0\n", "    desc[~np.isfinite(desc)] = 0.0\n    desc = desc * 1.0\n")
    assert edited != source
    fpfh.write_text(edited)
    artifacts.code_digest.cache_clear()  # the digest is computed once per process
    after = _chain_keys(copy, tmp_path)
    for stage in ("synth", "ingest", "segment"):
        assert after[stage] == before[stage], stage
    for stage in CHAIN[3:]:
        assert after[stage] != before[stage], stage
    assert artifacts.code_digest("extract", copy) != artifacts.code_digest("extract", artifacts.PACKAGE_ROOT)
    assert artifacts.code_digest("predict", copy) != artifacts.code_digest("predict", artifacts.PACKAGE_ROOT)
    assert artifacts.code_digest("segment", copy) == artifacts.code_digest("segment", artifacts.PACKAGE_ROOT)


def test_module_closure_follows_function_level_and_from_package_imports():
    names = {p.relative_to(artifacts.PACKAGE_ROOT).as_posix() for p in artifacts.module_closure("affordlearn.stages.extract")}
    # ``from affordlearn.geometry import segment_folder`` brings the submodule and what it imports.
    assert {"stages/extract.py", "features/featurise.py", "geometry/segment_folder.py", "capture/ingest.py",
            "features/fpfh.py", "features/material.py", "artifacts.py", "__init__.py"} <= names
    seg = {p.relative_to(artifacts.PACKAGE_ROOT).as_posix() for p in artifacts.module_closure("affordlearn.geometry.segment_folder")}
    assert not {"features/fpfh.py", "features/material.py", "features/vector.py", "synth/render.py"} & seg


def test_manifest_records_code_machine_and_input_datasets(tmp_path):
    up = artifacts.produce(_cfg(tmp_path), "synth", config={"v": 1}, build=lambda o: None)
    down = artifacts.produce(_cfg(tmp_path), "ingest", config={"v": 1}, inputs={"synth": up}, build=lambda o: None)
    m = down.manifest
    assert m["code"]["digest"] == artifacts.code_digest("ingest") and "stages/ingest.py" in m["code"]["modules"]
    assert m["inputs"]["synth"]["dataset"] == f"synth {up.key}"
    assert {"cpu_flags", "blas", "machine"} <= set(m["machine"])
    assert artifacts.dataset_of(tmp_path, down) == f"synth {up.key}"


def test_latest_is_the_artifact_last_built_or_reused(tmp_path):
    old = artifacts.produce(_cfg(tmp_path), "features", config={"data": "A"}, build=lambda o: None)
    time.sleep(0.01)
    new = artifacts.produce(_cfg(tmp_path), "features", config={"data": "B"}, build=lambda o: None)
    assert artifacts.find_latest(tmp_path, "features").key == new.key
    time.sleep(0.01)
    again = artifacts.produce(_cfg(tmp_path), "features", config={"data": "A"}, build=lambda o: None)
    assert again.key == old.key  # reused, not rebuilt, and now the latest
    assert artifacts.find_latest(tmp_path, "features").key == old.key
    assert not (old.path / artifacts.USED_DIR).exists()  # the mark lives outside the artifact


def test_resolution_built_from_one_train_refuses_mixed_inputs(tmp_path):
    train_a = artifacts.produce(_cfg(tmp_path), "train", config={"t": "a"}, build=lambda o: None)
    eval_a = artifacts.produce(_cfg(tmp_path), "select", config={}, inputs={"train": train_a}, build=lambda o: None)
    time.sleep(0.01)
    train_b = artifacts.produce(_cfg(tmp_path), "train", config={"t": "b"}, build=lambda o: None)
    eval_b = artifacts.produce(_cfg(tmp_path), "select", config={}, inputs={"train": train_b}, build=lambda o: None)
    assert artifacts.resolve_input(_cfg(tmp_path), "select").key == eval_b.key
    assert artifacts.resolve_input(_cfg(tmp_path), "select", built_from=train_a).key == eval_a.key
    with pytest.raises(AffordlearnError, match=f"inputs.select={eval_b.key} was not built from train artifact "
                                               f"{train_a.key} \\(mixed inputs\\)"):
        artifacts.resolve_input(_cfg(tmp_path, inputs={"select": eval_b.key}), "select", built_from=train_a)
    other = artifacts.produce(_cfg(tmp_path), "train", config={"t": "c"}, build=lambda o: None)
    with pytest.raises(AffordlearnError, match=f"no complete select artifact made from train artifact {other.key}"):
        artifacts.resolve_input(_cfg(tmp_path), "select", built_from=other)


def _extract(root, dataset):
    """ingest -> segment -> features of one capture folder, as `affordlearn extract` chains them."""
    def ingest_build(out):
        (out.dir / "dataset.json").write_text('{"root": "%s"}' % dataset)

    cfg = _cfg(root)
    ingest = artifacts.produce(cfg, "ingest", config={"captures": str(dataset)}, build=ingest_build)
    segment = artifacts.produce(cfg, "segment", config={}, inputs={"ingest": ingest}, build=lambda o: None)
    return artifacts.produce(cfg, "features", config={}, inputs={"segment": segment}, build=lambda o: None)


def test_readme_real_data_chain_after_another_dataset_uses_the_right_dataset(tmp_path, caplog):
    # `extract captures=A`, then another dataset B, then `extract captures=A` again (every stage
    # reused) and `train`: train must read A's features, and say so with the dataset.
    a = _extract(tmp_path, "/data/A")
    time.sleep(0.01)
    b = _extract(tmp_path, "/data/B")
    assert artifacts.resolve_input(_cfg(tmp_path), "features").key == b.key
    time.sleep(0.01)
    assert _extract(tmp_path, "/data/A").key == a.key
    features = artifacts.resolve_input(_cfg(tmp_path), "features")
    assert features.key == a.key and artifacts.dataset_of(tmp_path, features) == "/data/A"
    with caplog.at_level("INFO", logger="affordlearn"):
        train = artifacts.produce(_cfg(tmp_path), "train", config={}, inputs={"features": features}, build=lambda o: None)
    assert f"train: input features {a.key} (dataset: /data/A)" in caplog.text
    assert train.manifest["inputs"]["features"]["dataset"] == "/data/A"


def test_a_stage_whose_source_changes_while_it_runs_writes_nothing(tmp_path, monkeypatch):
    copy = tmp_path / "pkg" / "affordlearn"
    shutil.copytree(artifacts.PACKAGE_ROOT, copy, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    monkeypatch.setattr(artifacts, "PACKAGE_ROOT", copy)
    artifacts.code_digest.cache_clear()
    out = tmp_path / "out"
    kept = artifacts.produce(_cfg(out), "ingest", config={"v": 1}, build=lambda o: (o.dir / "a.txt").write_text("1"))
    assert kept.manifest["code"]["digest"] == artifacts.code_digest("ingest", copy)

    def edit_the_source(staging):
        (staging.dir / "a.txt").write_text("2")
        stage_module = copy / "stages" / "ingest.py"  # e.g. a merge into the checkout mid-run
        stage_module.write_text(stage_module.read_text() + "\n# edited\n")

    with pytest.raises(AffordlearnError, match=r"ingest: affordlearn's source .* changed while the stage ran"):
        artifacts.produce(_cfg(out, force=True), "ingest", config={"v": 1}, build=edit_the_source)
    # the complete artifact built before is untouched, and no staging folder is left behind
    assert (kept.path / "a.txt").read_text() == "1" and artifacts.read_manifest(kept.path) is not None
    assert sorted(p.name for p in (out / "ingest").iterdir() if p.name != artifacts.USED_DIR) == [kept.key]
    artifacts.code_digest.cache_clear()  # the edited copy hashes differently from now on
    assert artifacts.compute_key("ingest", {"v": 1}, {}, package_root=copy) != kept.key


def _train(root, features, config=None, trainable=1):
    return artifacts.produce(_cfg(root), "train", config=config or {"lmca": "x"}, inputs={"features": features},
                             build=lambda o: o.count(trainable_affordances=trainable))


def _synthetic_features(root, seed=0):
    synth = artifacts.produce(_cfg(root), "synth", config={"seed": seed}, build=lambda o: None)
    ingest = artifacts.produce(_cfg(root), "ingest", config={}, inputs={"synth": synth}, build=lambda o: None)
    segment = artifacts.produce(_cfg(root), "segment", config={}, inputs={"ingest": ingest}, build=lambda o: None)
    return artifacts.produce(_cfg(root), "features", config={}, inputs={"segment": segment}, build=lambda o: None)


def test_transfer_and_predict_default_to_the_synthetic_trained_model_never_the_latest(tmp_path):
    synthetic = _train(tmp_path, _synthetic_features(tmp_path))
    time.sleep(0.01)
    real = _train(tmp_path, _extract(tmp_path, "/data/mine"))  # the user's own data, trained last
    assert artifacts.resolve_input(_cfg(tmp_path), "train").key == real.key  # evaluate follows the last train
    assert artifacts.resolve_input(_cfg(tmp_path), "train", synthetic=True).key == synthetic.key
    # a real-data model only when named (inputs.train=, or predict's model=)
    named = _cfg(tmp_path, model=real.key)
    assert artifacts.resolve_input(named, "train", synthetic=True, option="model").key == real.key
    # with no synthetic model: one line saying so
    other = tmp_path / "other"
    _train(other, _extract(other, "/data/mine"))
    with pytest.raises(AffordlearnError, match="no complete train artifact made from synthetic captures"):
        artifacts.resolve_input(_cfg(other), "train", synthetic=True)


def test_a_failed_train_is_never_an_input_and_the_refusal_names_its_cause(tmp_path):
    features = _synthetic_features(tmp_path)
    good = _train(tmp_path, features, {"lmca": "good"})
    time.sleep(0.01)
    failed = artifacts.produce(_cfg(tmp_path), "train", config={"lmca": "bad", "affordances": ["stirring"]},
                               inputs={"features": features},
                               build=lambda o: (o.skip("stirring", "not trainable: 3 positives"),
                                                o.count(trainable_affordances=0)))
    assert artifacts.failure(good) is None
    cause = f"train artifact {failed.key}: no affordance could be trained (stirring: not trainable: 3 positives)"
    assert artifacts.failure(failed) == cause
    with pytest.raises(AffordlearnError, match=re.escape(cause + "; give another with inputs.train=<key>")):
        artifacts.resolve_input(_cfg(tmp_path), "train")  # the last train, refused with its cause
    with pytest.raises(AffordlearnError, match=re.escape(cause)):
        artifacts.resolve_input(_cfg(tmp_path, inputs={"train": failed.key}), "train")
    assert artifacts.resolve_input(_cfg(tmp_path), "train", synthetic=True).key == good.key  # passed over
    from affordlearn.runs import inventory

    status = {r["key"]: r["status"] for r in inventory(tmp_path) if r["stage"] == "train"}
    assert status == {good.key: "complete", failed.key: "complete, latest, failed (never an input)"}


def test_several_candidates_of_one_lineage_take_the_default_settings_or_are_refused(tmp_path):
    train = _train(tmp_path, _synthetic_features(tmp_path))
    default = {"associate": artifacts.effective_config(artifacts.stage_defaults("associate"))["associate"]}
    example = {"associate": {**default["associate"], "divergence": "symmetric_kl"}}
    kl = artifacts.produce(_cfg(tmp_path), "associate", config=default, inputs={"train": train}, build=lambda o: None)
    time.sleep(0.01)
    sym = artifacts.produce(_cfg(tmp_path), "associate", config=example, inputs={"train": train}, build=lambda o: None)
    assert artifacts.default_settings(kl) and not artifacts.default_settings(sym)
    assert artifacts.made_from(tmp_path, "associate", train) == [sym, kl]  # most recently used first
    assert artifacts.resolve_input(_cfg(tmp_path), "associate", built_from=train).key == kl.key  # not the latest
    third = artifacts.produce(_cfg(tmp_path), "associate", config={"associate": {**default["associate"], "k_nearest": 2}},
                              inputs={"train": train}, build=lambda o: None)
    shutil.rmtree(kl.path)
    with pytest.raises(AffordlearnError) as refusal:
        artifacts.resolve_input(_cfg(tmp_path), "associate", built_from=train)
    assert str(refusal.value).endswith(
        f"2 associate artifacts made from train artifact {train.key}, none with the default settings: "
        f"{third.key} (synth {artifacts.upstream(tmp_path, train, 'synth').key}, other settings), "
        f"{sym.key} (synth {artifacts.upstream(tmp_path, train, 'synth').key}, other settings); "
        "choose one with inputs.associate=<key>")


def test_on_error_fail_refuses_a_reused_artifact_that_skipped_items(tmp_path):
    made = artifacts.produce(_cfg(tmp_path), "ingest", config={}, build=lambda o: o.skip("Mug004", "8-bit depth"))
    assert artifacts.produce(_cfg(tmp_path), "ingest", config={}, build=lambda o: None).key == made.key
    with pytest.raises(AffordlearnError, match="on_error=fail but this reused ingest artifact skipped 1 item"):
        artifacts.produce(_cfg(tmp_path, on_error="fail"), "ingest", config={}, build=lambda o: None)


def test_the_commands_own_settings_pick_among_synthetic_models(tmp_path):
    # `make paper-tables SEED=1` after the seed-0 run: its transfer scores the seed-1 model
    seed0 = _train(tmp_path, _synthetic_features(tmp_path, seed=0), {"seed": 0})
    seed1 = _train(tmp_path, _synthetic_features(tmp_path, seed=1), {"seed": 1})
    for seed, expected in ((1, seed1), (0, seed0)):
        assert artifacts.resolve_input(_cfg(tmp_path, seed=seed), "train", synthetic=True).key == expected.key
    with pytest.raises(AffordlearnError, match="2 train artifacts made from synthetic captures, none with the default"):
        artifacts.resolve_input(_cfg(tmp_path, seed=2), "train", synthetic=True)
