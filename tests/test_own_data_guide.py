"""docs/OWN_DATA.md, followed as written, on a small folder of captures made here.

The guide marks the blocks a user types with ``<!-- walkthrough: <name> -->``. This test reads
those blocks, not copies of them: it writes the guide's Kinect v1 ``intrinsics.json`` into two
user folders (synthetic captures re-laid under user names, one with a ``labels.csv`` written as
the guide says, one without), then runs each block's commands through the command line's entry
point in this process (``tests.conftest.affordlearn``), in a fresh working directory. Only
settings that make the run small are appended (fewer synthetic objects, splits and codebook
words, no CNN), never one the guide's commands depend on.
A renamed key, a moved output or a stage that stops accepting the guide's options fails here.
"""

from __future__ import annotations

import csv
import json
import re
import shlex
import shutil
import subprocess
from pathlib import Path

import pandas as pd
import pytest

from tests.conftest import affordlearn

ROOT = Path(__file__).resolve().parents[1]
GUIDE = ROOT / "docs" / "OWN_DATA.md"

#: What keeps the run small, per stage (appended after the guide's own arguments).
SMALL = {
    "synth": ["synth.n_objects=12", "synth.n_captures=30", "synth.materials.crops_per_class=2",
              "synth.plan.iterations=300", "synth.contact_sheet.n=4"],
    "extract": ["features.fpfh.words=[6,6,6]", "features.hog.words=6", "features.material.classifier.n_pca=8",
                "features.material.classifier.n_gmm=2", "features.cnn.model=absent.onnx"],
    "train": ["split.n_splits=2", "split.cv_folds=2", "lmca.cs=[1.0]", "lmca.lams=[1.0]", "lmca.n_neighbors=1"],
}
#: How many synthetic objects become the user's labelled and unlabelled objects.
LABELLED_OBJECTS = 8
UNLABELLED_OBJECTS = 3


def guide_blocks(text: str) -> dict[str, str]:
    """``{name: body}`` of every fenced block the guide marks ``<!-- walkthrough: name -->``."""
    blocks = dict(re.findall(r"<!-- walkthrough: ([\w-]+) -->\n```\w*\n(.*?)```", text, flags=re.DOTALL))
    assert blocks, f"{GUIDE}: no <!-- walkthrough: ... --> blocks"
    return blocks


def commands(block: str) -> list[list[str]]:
    """The block's command lines as argument lists (``affordlearn`` dropped, comments cut)."""
    lines = [line.split(" #", 1)[0].strip() for line in block.replace("\\\n", " ").splitlines()]
    out = []
    for line in filter(None, lines):
        words = shlex.split(line)
        assert words[0] == "affordlearn", f"{GUIDE}: a walkthrough line that is not an affordlearn command: {line}"
        out.append(words[1:])
    return out


def relay(synth_captures: Path, target: Path, objects: list[str], intrinsics: dict, labels: bool) -> dict[str, str]:
    """Copy the synthetic ``objects``' captures into ``target`` as ``obj-NN/obj-NN_VVV_{rgb,depth}``.

    Returns {user object: synthetic object}. With ``labels``, writes labels.csv as the guide's
    section 3 shows it: object, category, material, then the affordance columns.
    """
    target.mkdir(parents=True)
    (target / "intrinsics.json").write_text(json.dumps(intrinsics))
    names = {}
    for n, source in enumerate(objects):
        user = f"obj-{n:02d}"
        names[user] = source
        (target / user).mkdir()
        rgbs = sorted((synth_captures / source).glob("*_rgb.*"))
        for v, rgb in enumerate(rgbs):
            stem = rgb.name[: -len("_rgb" + rgb.suffix)]
            shutil.copyfile(rgb, target / user / f"{user}_{v:03d}_rgb{rgb.suffix}")
            shutil.copyfile(synth_captures / source / f"{stem}_depth.png", target / user / f"{user}_{v:03d}_depth.png")
    if labels:
        synthetic = pd.read_csv(synth_captures / "labels.csv").set_index("object")
        rows = synthetic.loc[list(names.values())].reset_index(drop=True)
        rows.insert(0, "object", list(names))
        rows.to_csv(target / "labels.csv", index=False)
    return names


class Walkthrough:
    def __init__(self, cwd: Path):
        self.cwd = cwd
        self.runs: list[tuple[list[str], subprocess.CompletedProcess]] = []

    def run(self, args: list[str], small: bool = True) -> subprocess.CompletedProcess:
        extra = SMALL.get(args[0], []) if small else []
        done = affordlearn(*args, cwd=self.cwd) if args[0] in ("list",) else affordlearn(*args, *extra, "n_jobs=1",
                                                                                          cwd=self.cwd)
        self.runs.append((args, done))
        return done

    def run_block(self, block: str, substitute: dict[str, str] | None = None) -> list[subprocess.CompletedProcess]:
        for placeholder, value in (substitute or {}).items():
            block = block.replace(placeholder, value)
        assert "<" not in block, f"an unfilled placeholder in the guide's block: {block}"
        results = []
        for args in commands(block):
            done = self.run(args)
            assert done.returncode == 0, f"affordlearn {' '.join(args)} exited {done.returncode}:\n{done.stderr[-2000:]}"
            results.append(done)
        return results


def _artifact(cwd: Path, stage: str, dataset: Path) -> Path:
    """The complete artifact of ``stage`` whose ingest read ``dataset``."""
    from affordlearn import artifacts

    outputs = cwd / "outputs"
    found = [a for a in artifacts.complete_artifacts(outputs, stage)
             if artifacts.dataset_of(outputs, a) == str(dataset.resolve())]
    assert len(found) == 1, f"{stage} artifacts of {dataset}: {[a.key for a in found]}"
    return found[0].path


@pytest.fixture(scope="module")
def walkthrough(tmp_path_factory):
    blocks = guide_blocks(GUIDE.read_text())
    cwd = tmp_path_factory.mktemp("user")
    walk = Walkthrough(cwd)
    # section 4's model block: synth, extract, train (the synthetic model predict uses)
    walk.run_block(blocks["model"])
    synth_captures = next((cwd / "outputs" / "synth").glob("*/captures"))
    synthetic_objects = sorted(p.name for p in synth_captures.iterdir() if p.is_dir())
    assert len(synthetic_objects) >= LABELLED_OBJECTS + UNLABELLED_OBJECTS
    intrinsics = json.loads(blocks["kinect-v1-intrinsics"])
    new = relay(synth_captures, cwd / "my-new-captures", synthetic_objects[-UNLABELLED_OBJECTS:], intrinsics, labels=False)
    labelled = relay(synth_captures, cwd / "my-captures", synthetic_objects[:LABELLED_OBJECTS], intrinsics, labels=True)
    # section 4's predict block: find the synthetic model's key in `affordlearn list`, predict with it
    listing = walk.run(commands(blocks["predict"])[0])
    assert listing.returncode == 0, listing.stderr
    rows = [line.split() for line in listing.stdout.splitlines()[1:]]
    synthetic_train = [r[1] for r in rows if r[0] == "train" and r[2] == "synth"]  # dataset "synth <key>"
    assert len(synthetic_train) == 1, listing.stdout
    walk.run_block(blocks["predict"], {"<train key>": synthetic_train[0]})
    # section 5's labelled block
    walk.run_block(blocks["labelled"])
    # labels.csv is needed to train: extract of the unlabelled folder says so in one line
    refused = walk.run(["extract", "captures=my-new-captures"])
    return walk, new, labelled, refused


def test_predict_writes_the_files_the_guide_lists_for_every_new_capture(walkthrough):
    walk, new, _, _ = walkthrough
    from affordlearn import artifacts

    predicts = artifacts.complete_artifacts(walk.cwd / "outputs", "predict")
    assert len(predicts) == 1
    art = predicts[0].path
    captures = sorted(p.name[: -len("_rgb.jpg")] for p in (walk.cwd / "my-new-captures").rglob("*_rgb.jpg"))
    assert len(captures) >= UNLABELLED_OBJECTS * 2
    long = pd.read_csv(art / "predictions.csv")
    assert list(long.columns) == ["capture", "affordance", "method", "score", "predicted", "n_models"]
    assert sorted(long["capture"].unique()) == captures
    assert set(long["method"]) == {"lmca_shared"}  # the guide's default method
    assert long["score"].between(0, 1).all() and set(long["predicted"]) <= {0, 1}
    assert ((long["score"] >= 0.5) == (long["predicted"] == 1)).all()  # LMCA-R shared's threshold
    wide = pd.read_csv(art / "affordances.csv", keep_default_na=False)
    assert sorted(wide["capture"]) == captures
    predictions = json.loads((art / "predictions.json").read_text())
    assert predictions["method"] == "lmca_shared" and predictions["threshold"] == 0.5
    per_capture = predictions["captures"]
    assert sorted(per_capture) == captures
    for capture, info in per_capture.items():
        scores = long[long["capture"] == capture].set_index("affordance")
        assert info["affordances"] == [a for a in scores.index if scores.loc[a, "predicted"] == 1]
        assert info["score"] == pytest.approx(scores["score"].to_dict(), abs=1e-6)
        assert wide.set_index("capture").loc[capture, "predicted"] == ";".join(info["affordances"])
    # one picture per capture, the batch's sheet, and per object the mean over its views
    assert sorted(p.stem for p in (art / "pictures").glob("*.png")) == captures
    assert (art / "contact_sheet.png").stat().st_size > 0
    per_object = pd.read_csv(art / "per_object.csv")
    folder_of = {p.name[: -len("_rgb.jpg")]: p.parent.name for p in (walk.cwd / "my-new-captures").rglob("*_rgb.jpg")}
    objects = long.assign(object=long["capture"].map(folder_of))  # an object is its captures' folder
    for (obj, affordance), views in objects.groupby(["object", "affordance"]):
        row = per_object[(per_object["object"] == obj) & (per_object["affordance"] == affordance)]
        assert len(row) == 1 and int(row["n_views"].iloc[0]) == len(views)
        assert float(row["score"].iloc[0]) == pytest.approx(views["score"].mean(), abs=1e-5)


def test_the_labelled_walkthrough_trains_on_the_users_objects_and_writes_table1(walkthrough):
    walk, _, labelled, _ = walkthrough
    from affordlearn import artifacts

    outputs = walk.cwd / "outputs"
    features = _artifact(walk.cwd, "features", walk.cwd / "my-captures")
    with open(features / "labels.csv", newline="") as f:
        objects = {row["object"] for row in csv.DictReader(f)}
    assert objects == set(labelled)  # the user's object ids, from the folder names
    assert (artifacts.upstream(outputs, artifacts.Artifact("features", features.name, features,
                                                           artifacts.read_manifest(features)), "segment").path
            / "contact_sheet.png").is_file()
    trains = [a for a in artifacts.complete_artifacts(outputs, "train")
              if artifacts.upstream(outputs, a, "features").path == features]
    assert len(trains) == 1 and trains[0].config["split"]["group_by"] == "object"
    results = pd.read_csv(trains[0].file("results.csv"))
    assert (results["status"] == "ok").any()
    evaluates = [a for a in artifacts.complete_artifacts(outputs, "evaluate")
                 if artifacts.upstream(outputs, a, "train").key == trains[0].key]
    assert len(evaluates) == 1
    assert evaluates[0].file("table1.md").read_text().count("|") > 10


def test_without_labels_csv_extract_refuses_in_one_line_naming_it(walkthrough):
    _, _, _, refused = walkthrough
    assert refused.returncode == 2
    assert "Traceback" not in refused.stderr
    errors = [line for line in refused.stderr.splitlines() if "error" in line]
    assert len(errors) == 1 and "labels.csv" in errors[0]


def test_the_guide_shows_every_intrinsics_key_the_reader_checks():
    from affordlearn.capture.dataset import INTRINSICS_KEYS

    text = GUIDE.read_text()
    intrinsics = json.loads(guide_blocks(text)["kinect-v1-intrinsics"])
    assert tuple(intrinsics) == INTRINSICS_KEYS
    for key in INTRINSICS_KEYS:
        assert f"`{key}`" in text


def test_every_setting_the_guide_names_is_a_key_of_extract(compose_cfg):
    from omegaconf import OmegaConf

    cfg = compose_cfg("extract")
    named = set(re.findall(r"`((?:ingest|segment|features|split)\.[\w.]+)", GUIDE.read_text()))
    assert {"segment.shadow_baseline_m", "segment.depth_max_m", "ingest.index_file"} <= named
    for key in sorted(k.rstrip(".") for k in named):
        if key.startswith("split."):  # train's
            continue
        assert OmegaConf.select(cfg, key, default="absent") != "absent", f"{GUIDE}: {key} is not a config key"


def test_an_intrinsics_key_on_the_command_line_replaces_the_files_and_eight_replace_the_file(tmp_path, compose_cfg):
    """Section 2: `ingest.intrinsics.fx=525.0` on the default layout; all eight: no intrinsics.json needed."""
    from affordlearn.stages import ingest
    from tests.conftest import write_tiny_dataset

    data = write_tiny_dataset(tmp_path / "data")
    one = ingest.run(compose_cfg("ingest", [f"captures={data}", f"outputs_root={tmp_path / 'a'}",
                                            "ingest.intrinsics.fx=525.0"]))
    written = json.loads(one.file("intrinsics.json").read_text())
    assert written["fx"] == 525.0 and written["fy"] == 57.0 and written["width"] == 64  # the rest: the file's
    camera = json.loads((data / "intrinsics.json").read_text())
    (data / "intrinsics.json").unlink()
    every = ingest.run(compose_cfg("ingest", [f"captures={data}", f"outputs_root={tmp_path / 'b'}",
                                              *(f"ingest.intrinsics.{k}={v}" for k, v in camera.items())]))
    assert json.loads(every.file("intrinsics.json").read_text()) == camera
