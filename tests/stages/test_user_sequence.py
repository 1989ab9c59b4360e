"""Issue 36's sequence, as a new user runs it, in one temporary outputs root (skips without doa-rgbd).

A tiny synthetic pipeline stands for `make paper-tables` (synth -> extract -> train -> evaluate ->
select -> associate -> project); then a small folder of two doa-rgbd objects (three views each, and
one capture with an 8-bit depth image) is extracted, a train on it fails, and evaluate, transfer,
predict without model=, report (twice), the associate example and the bad settings each do what a
user can trust: inputs by lineage, never a failed train, every bad setting refused before any work.
Every command runs through the real command line (``affordlearn.cli.main``) in this process
(``tests.conftest.affordlearn``).
"""

from __future__ import annotations

import shutil
from pathlib import Path

import cv2
import numpy as np
import pandas as pd
import pytest

from affordlearn import artifacts
from tests.conftest import affordlearn

SHARED = Path(__file__).resolve().parents[2].parent / "shared"
DOA = SHARED / "data" / "doa-rgbd"
OBJECTS = {"Knife": ["Knife001", "Knife002", "Knife003"], "Mug": ["Mug001", "Mug002", "Mug003"]}
TINY_SYNTH = ["synth.n_objects=6", "synth.n_captures=15", "synth.materials.crops_per_class=2",
              "synth.plan.iterations=300", "synth.contact_sheet.n=4"]
#: few codebook words and a small material model (transfer and predict featurise as the model's extract did)
SMALL_EXTRACT = ["features.fpfh.words=[6,6,6]", "features.hog.words=6", "features.material.classifier.n_pca=8",
                 "features.material.classifier.n_gmm=2"]
#: few splits, a one-point grid and 1-NN, so 15 synthetic captures train (each class needs k + 1 per CV fold)
SMALL_TRAIN = ["split.n_splits=2", "split.cv_folds=2", "split.train_fraction=0.8", "lmca.n_neighbors=1",
               "lmca.cs=[1.0]", "lmca.lams=[1.0]"]
SMALL_TRANSFER = ["evaluate.pca_max_components=2", "lmca_shared.shift_folds=2", "lmca_shared.shift_layouts=1",
                  "lmca_shared.cnn_components=2"]


def small_folder(target: Path) -> Path:
    """Three views of Knife and of Mug (copies), their labels, and one capture with an 8-bit depth image."""
    target.mkdir()
    shutil.copy(DOA / "intrinsics.json", target / "intrinsics.json")
    labels = pd.read_csv(DOA / "labels.csv")
    labels[labels["object"].isin(list(OBJECTS))].to_csv(target / "labels.csv", index=False)
    for obj, captures in OBJECTS.items():
        (target / obj).mkdir()
        for capture in captures:
            for suffix in ("_rgb.jpg", "_depth.png"):
                shutil.copy(DOA / obj / f"{capture}{suffix}", target / obj)  # ingest refuses links out of the root
    depth = cv2.imread(str(DOA / "Mug" / "Mug004_depth.png"), cv2.IMREAD_UNCHANGED)
    shutil.copy(DOA / "Mug" / "Mug004_rgb.jpg", target / "Mug")
    cv2.imwrite(str(target / "Mug" / "Mug004_depth.png"), (depth // 16).clip(0, 255).astype(np.uint8))
    return target


def run(*args: str) -> tuple[int, str, str]:
    """Exit status, stdout and stderr of ``affordlearn <args>``."""
    done = affordlearn(*args)
    return done.returncode, done.stdout, done.stderr


def refused(code: int, err: str, *expected: str) -> str:
    """Exit status 2 with one ``affordlearn <stage>: error:`` line (no traceback) holding ``expected``."""
    errors = [line for line in err.splitlines() if line.startswith("affordlearn ")]
    assert code == 2 and "Traceback" not in err and len(errors) == 1, err
    for text in expected:
        assert text in errors[0], (text, errors[0])
    return errors[0]


@pytest.mark.slow
@pytest.mark.shared
def test_a_new_users_sequence_uses_the_inputs_it_should(tmp_path):
    if not DOA.exists():
        pytest.skip(f"needs {DOA} (the shared data beside the checkout), which is absent")
    root = tmp_path / "outputs"
    base = [f"outputs_root={root}", "n_jobs=1"]
    # `make paper-tables`, tiny
    for stage, extra in (("synth", TINY_SYNTH), ("extract", SMALL_EXTRACT), ("train", SMALL_TRAIN), ("evaluate", ["evaluate.pca_max_components=2"]),
                         ("select", ["select.formats=[png]"]), ("associate", []),
                         ("project", ["project.objects_per_affordance=1"])):
        code, _, err = run(stage, *base, *extra)
        assert code == 0, (stage, err)
    synthetic_train = artifacts.find_latest(root, "train")
    assert artifacts.is_synthetic(root, synthetic_train)

    # the bad settings: one line, exit 2, before any work (nothing new under the outputs root)
    before = sorted(p.relative_to(root) for p in root.rglob("*") if ".used" not in p.parts)
    folder = small_folder(tmp_path / "doa-small")
    refused(*run("train", *base, "+split.grup_by=object")[::2], "split.grup_by: no such setting")
    refused(*run("predict", *base, f"captures={folder}", "method=lmca_sharde")[::2],
            "method=lmca_sharde: must be one of lmca, knn, svm, cnn_svm, lmca_shared")
    refused(*run("predict", *base, f"captures={folder}", "lmca_shared.cnn_components=-1")[::2],
            "lmca_shared.cnn_components=-1: must be an integer >= 0")
    assert sorted(p.relative_to(root) for p in root.rglob("*") if ".used" not in p.parts) == before

    # the user's folder: extracted (the 8-bit capture skipped), then a train on it that cannot train
    code, _, err = run("extract", *base, f"captures={folder}", *SMALL_EXTRACT)
    assert code == 0, err
    refused(*run("train", *base, "+affordance=stirring")[::2],
            "no affordance could be trained (stirring: not trainable: 2 positives)")  # in the training side
    failed = artifacts.find_latest(root, "train")
    assert failed.key != synthetic_train.key and artifacts.failure(failed) is not None
    # the next stage names the cause instead of running on it
    refused(*run("evaluate", *base)[::2], f"train artifact {failed.key}: no affordance could be trained",
            "give another with inputs.train=<key>")

    # transfer scores the model trained on synthetic captures, never the latest (real, failed) train
    code, _, err = run("transfer", *base, f"captures={folder}", *SMALL_TRANSFER)
    assert code == 0, err
    transfer = artifacts.complete_artifacts(root, "transfer")[0]
    assert transfer.manifest["inputs"]["train"]["key"] == synthetic_train.key
    scored = pd.read_csv(transfer.file("transfer.csv"))
    assert "pouring" in set(scored["affordance"])  # Mug pours, Knife does not; the synthetic model trained it

    # predict without model=: the same synthetic-trained model, and every capture gets its vote shares
    code, _, err = run("predict", *base, f"captures={folder}", *SMALL_TRANSFER)
    assert code == 0, err
    predicted = artifacts.complete_artifacts(root, "predict")[0]
    assert predicted.manifest["inputs"]["train"]["key"] == synthetic_train.key
    shares = pd.read_csv(predicted.file("predictions.csv"))
    assert set(shares["capture"]) == {c for cs in OBJECTS.values() for c in cs}  # Mug004 skipped by ingest
    assert shares["score"].notna().all() and shares["affordance"].nunique() >= 1
    # on_error=fail fails on the reused ingest that skipped the 8-bit capture
    refused(*run("predict", *base, f"captures={folder}", *SMALL_TRANSFER, "on_error=fail")[::2],
            "on_error=fail but this reused ingest artifact skipped 1 item(s), e.g. Mug004")

    # report: the synthetic train's evaluate, its transfer (named by dataset), its training data named truly
    code, out, err = run("report", *base)
    assert code == 0, err
    report = artifacts.find_latest(root, "report")
    md = report.file("report.md").read_text()
    assert f"## 5. Synthetic to real: {folder.name}" in md and "Not run" not in md
    assert report.manifest["inputs"]["transfer"]["key"] == transfer.key
    synth_key = artifacts.upstream(root, synthetic_train, "synth").key
    assert f"measured on the synthetic data (synth {synth_key})" in md
    assert f"transfer `{transfer.key}` scored `{folder}`" in md  # provenance: the training data, then the real
    code, _, err = run("report", *base)  # again: the same inputs, the same artifact
    assert code == 0 and artifacts.find_latest(root, "report").key == report.key, err

    # the README's associate example makes another Table 2; the default report keeps the default one
    example = ["associate.divergence=symmetric_kl"]
    refused(*run("associate", *base, *example)[::2], f"train artifact {failed.key}")  # the latest train failed
    code, _, err = run("associate", *base, *example, f"inputs.train={synthetic_train.key}")
    assert code == 0, err
    assert len(artifacts.made_from(root, "associate", synthetic_train)) == 2
    code, _, err = run("report", *base)
    assert code == 0 and artifacts.find_latest(root, "report").key == report.key, err
