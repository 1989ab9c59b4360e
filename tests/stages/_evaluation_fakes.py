"""A small features artifact with known structure, for the train / evaluate / predict stage tests.

Written with ``artifacts.produce`` (real manifest, real key), never by running extract:
- 24 objects x 3 views = 72 captures, 20 named feature columns, a 16-d "CNN embedding";
- ``stirring`` (8 objects) is carried by columns 0-1 and ``pouring`` (12 objects) by column 2,
  so a working learner scores well on both; the other 17 columns are noise;
- ``spraying`` has one positive object (3 captures: 2 in training, not trainable with k = 3),
  ``eating_from`` has no positive at all.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from affordlearn import artifacts

AFFORDANCES = ["stirring", "pouring", "spraying", "eating_from"]
N_OBJECTS, VIEWS, D, E_DIM = 24, 3, 20, 16
STIRRING = set(range(0, 24, 3))           # 8 objects
POURING = set(range(0, 24, 2))            # 12 objects
SPRAYING = {5}

FAST = ["split.n_splits=3", "lmca.cs=[1.0]", "lmca.lams=[0.01,0.3]", "lmca.max_iter=80", "n_jobs=1"]


def dataset(seed: int = 0):
    """(X, E, captures, labels DataFrame) of the fake dataset."""
    rng = np.random.default_rng(seed)
    base = rng.normal(size=(N_OBJECTS, D))
    rows, X, E = [], [], []
    for obj in range(N_OBJECTS):
        vec = base[obj].copy()
        vec[0] += 3.0 * (obj in STIRRING)
        vec[1] += 2.0 * (obj in STIRRING)
        vec[2] += 3.0 * (obj in POURING)
        emb = rng.normal(size=E_DIM)
        emb[0] += 3.0 * (obj in STIRRING)
        emb[1] += 3.0 * (obj in POURING)
        for view in range(VIEWS):
            capture = f"Obj{obj:02d}{view + 1:03d}"
            X.append(vec + 0.3 * rng.normal(size=D))
            E.append(emb + 0.3 * rng.normal(size=E_DIM))
            rows.append({"capture": capture, "object": f"Obj{obj:02d}", "stirring": int(obj in STIRRING),
                         "pouring": int(obj in POURING), "spraying": int(obj in SPRAYING), "eating_from": 0})
    labels = pd.DataFrame(rows)
    return np.asarray(X), np.asarray(E, dtype=np.float32), labels["capture"].to_numpy(), labels


def make_features_artifact(outputs: Path, with_cnn: bool = True, seed: int = 0) -> artifacts.Artifact:
    X, E, captures, labels = dataset(seed)
    columns = ["volume[0]"] + [f"shape_primitive[{i}]" for i in range(3)] + [f"hog[{i}]" for i in range(D - 4)]

    def build(out: artifacts.Staging) -> None:
        np.savez(out.dir / "features.npz", X=X, captures=captures.astype(str), columns=np.array(columns))
        pd.DataFrame([{"group": "volume", "start": 0, "stop": 1, "width": 1, "point_based": 0},
                      {"group": "shape_primitive", "start": 1, "stop": 4, "width": 3, "point_based": 0},
                      {"group": "hog", "start": 4, "stop": D, "width": D - 4, "point_based": 0}]
                     ).to_csv(out.dir / "groups.csv", index=False)
        labels.to_csv(out.dir / "labels.csv", index=False)
        if with_cnn:
            # stored in reverse order: consumers must align by capture name
            np.savez(out.dir / "cnn.npz", E=E[::-1], captures=captures[::-1].astype(str))

    cfg = {"outputs_root": str(outputs), "force": False, "on_error": "skip"}
    return artifacts.produce(cfg, "features", config={"fake": "evaluation", "cnn": with_cnn, "seed": seed},
                             inputs={}, build=build)


def make_trained(outputs: Path) -> tuple[artifacts.Artifact, artifacts.Artifact]:
    """The fake features artifact and a train artifact fitted on it with :data:`FAST`."""
    from affordlearn.stages import train

    features = make_features_artifact(outputs)
    return features, train.run(compose("train", outputs, FAST))


def compose(stage: str, outputs: Path, overrides: list[str] | None = None):
    from hydra import compose as hydra_compose, initialize_config_dir

    from affordlearn.stages._common import CONF_DIR

    with initialize_config_dir(CONF_DIR, version_base="1.3"):
        return hydra_compose(stage, overrides=[f"outputs_root={outputs}", *(overrides or [])])
