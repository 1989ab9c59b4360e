"""A small fake upstream pipeline (ingest -> segment -> features -> train -> evaluate) for the
analysis stage tests, written with ``artifacts.produce`` so manifests and the input chain are real.

Feature groups, transforms and per-point codes are built so the answers are known:
- ``rolling`` and ``tool`` weigh the FPFH group, ``stacking`` and ``stirring`` the shape group
  (so each pair are each other's nearest affordance), ``spraying`` has no model (not trainable);
- in every capture the upper half of the object falls in FPFH codeword 0, the lower half in 5,
  and rolling's transform weighs codeword 0 most, so the upper half is where importance peaks;
- a fake synth artifact's truth/ labels the upper third of every object "handle" and the rest
  "body", so rolling bound to the handle has a lift above 1 and tool's (FPFH too) as well.
"""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pandas as pd

from affordlearn import artifacts

GROUPS = [  # name, width, point_based
    ("volume", 1, 0),
    ("shape_primitive", 3, 0),
    ("intensity_grad1", 4, 1),
    ("color_quantization", 5, 1),
    ("fpfh_r5cm", 6, 1),
    ("material", 3, 0),
]
AFFORDANCES = ["rolling", "stacking", "tool", "stirring", "spraying"]
TRAINED = ["rolling", "stacking", "tool", "stirring"]
OBJECTS = ["Ball", "Box", "Can", "Knife", "Cup"]
LABELS = {  # object -> affordance vector in AFFORDANCES order
    "Ball": (1, 0, 0, 0, 0),
    "Box": (0, 1, 0, 0, 0),
    "Can": (1, 1, 0, 0, 1),
    "Knife": (0, 0, 1, 1, 0),
    "Cup": (1, 0, 1, 1, 0),
}
VIEWS = 2
N_SPLITS = 25
INTRINSICS = {"width": 160, "height": 120, "fx": 150.0, "fy": 150.0, "cx": 80.0, "cy": 60.0, "depth_scale": 1000.0, "depth_max_m": 4.0}


def group_table() -> pd.DataFrame:
    rows, start = [], 0
    for name, width, point_based in GROUPS:
        rows.append({"group": name, "start": start, "stop": start + width, "width": width, "point_based": point_based})
        start += width
    return pd.DataFrame(rows)


def n_columns() -> int:
    return sum(w for _, w, _ in GROUPS)


def column_names() -> list[str]:
    return [f"{name}[{i}]" for name, width, _ in GROUPS for i in range(width)]


def base_profile(affordance: str) -> np.ndarray:
    """Expected column magnitudes of an affordance's transform (before noise)."""
    table = group_table().set_index("group")
    profile = np.full(n_columns(), 0.02)
    if affordance in ("rolling", "tool"):
        fpfh = table.loc["fpfh_r5cm"]
        profile[fpfh.start : fpfh.stop] = [1.0, 0.3, 0.2, 0.1, 0.1, 0.05]
        grad = table.loc["intensity_grad1"]
        profile[grad.start : grad.stop] = 0.0  # pruned by the penalty
    if affordance in ("stacking", "stirring"):
        shape = table.loc["shape_primitive"]
        profile[shape.start : shape.stop] = [0.2, 0.2, 1.5]
        colour = table.loc["color_quantization"]
        profile[colour.start : colour.stop] = [0.5, 0.1, 0.1, 0.1, 0.1]
    return profile


def transforms_for(affordance: str, rng: np.random.Generator, d: int = 3) -> np.ndarray:
    """25 transforms whose column norms scatter around ``base_profile``."""
    profile = base_profile(affordance)
    out = np.zeros((N_SPLITS, d, profile.size))
    for s in range(N_SPLITS):
        directions = rng.normal(size=(d, profile.size))
        directions /= np.linalg.norm(directions, axis=0, keepdims=True)
        scale = np.abs(profile * (1.0 + 0.1 * rng.normal(size=profile.size)))
        out[s] = directions * scale
    return out


def captures() -> list[tuple[str, str]]:
    return [(f"{obj}{v:03d}", obj) for obj in OBJECTS for v in range(VIEWS)]


def object_points(index: int) -> tuple[np.ndarray, np.ndarray]:
    """A 20 x 12 grid of points on a plane 0.8 m in front of the camera, and its pixels."""
    rows, cols = np.mgrid[30:90:3, 60:96:3]
    rows, cols = rows.ravel() + index % 3, cols.ravel()
    z = np.full(rows.size, 0.8) + 0.001 * cols
    x = (cols - INTRINSICS["cx"]) * z / INTRINSICS["fx"]
    y = (rows - INTRINSICS["cy"]) * z / INTRINSICS["fy"]
    return np.column_stack([x, y, z]).astype(np.float32), np.column_stack([rows, cols]).astype(np.int32)


def point_codes(pixel: np.ndarray) -> dict[str, np.ndarray]:
    """Per-point bins: FPFH codeword 0 in the upper half, 5 in the lower half (known answer)."""
    upper = pixel[:, 0] < np.median(pixel[:, 0])
    n = len(pixel)
    codes = {
        "intensity_grad1": (np.arange(n) % 4).astype(np.int16),
        "color_quantization": np.where(upper, 0, 1).astype(np.int16),
        "fpfh_r5cm": np.where(upper, 0, 5).astype(np.int16),
    }
    codes["intensity_grad1"][:5] = -1  # undefined for a few points
    return codes


def make_pipeline(root: Path, seed: int = 0, with_parts: bool = True) -> dict[str, artifacts.Artifact]:
    """Write the fake artifacts into ``root / 'outputs'``; return them by stage."""
    outputs = root / "outputs"
    dataset = root / "dataset"
    cfg = {"outputs_root": str(outputs)}
    rng = np.random.default_rng(seed)
    caps = captures()

    for i, (capture, obj) in enumerate(caps):
        (dataset / obj).mkdir(parents=True, exist_ok=True)
        image = np.zeros((INTRINSICS["height"], INTRINSICS["width"], 3), np.uint8)
        image[:, :] = (40 + 20 * i, 120, 200)
        cv2.imwrite(str(dataset / obj / f"{capture}_rgb.png"), image)

    def build_ingest(out):
        (out.dir / "dataset.json").write_text(json.dumps({"root": str(dataset)}))
        (out.dir / "intrinsics.json").write_text(json.dumps(INTRINSICS))
        rows = [{"capture": c, "object": o, "rgb": f"{o}/{c}_rgb.png", "depth": f"{o}/{c}_depth.png",
                 **dict(zip(AFFORDANCES, LABELS[o]))} for c, o in caps]
        pd.DataFrame(rows).to_csv(out.dir / "index.csv", index=False)

    def build_synth(out):
        (out.dir / "truth").mkdir()
        from affordlearn.synth.catalogue import PART_NAMES

        names = ["none", *PART_NAMES]  # label 1 = body, 2 = handle
        assert names[1:3] == ["body", "handle"]
        pd.DataFrame({"label": range(len(names)), "part": names}).to_csv(out.dir / "truth" / "part_names.csv", index=False)
        rows = []
        for i, (capture, obj) in enumerate(caps):
            _, pixel = object_points(i)
            image = np.zeros((INTRINSICS["height"], INTRINSICS["width"]), np.uint8)
            upper_third = pixel[:, 0] < np.quantile(pixel[:, 0], 1 / 3)
            image[pixel[:, 0], pixel[:, 1]] = np.where(upper_third, 2, 1)
            cv2.imwrite(str(out.dir / "truth" / f"{capture}_parts.png"), image)
            rows.append({"capture": capture, "object": obj, "parts": f"truth/{capture}_parts.png"})
        pd.DataFrame(rows).to_csv(out.dir / "truth" / "truth.csv", index=False)

    synth = artifacts.produce(cfg, "synth", config={"fake": 1}, inputs={}, build=build_synth) if with_parts else None
    ingest = artifacts.produce(cfg, "ingest", config={"fake": 1}, inputs={"synth": synth} if synth else {},
                               build=build_ingest)

    def build_segment(out):
        (out.dir / "masks").mkdir()
        for i, (capture, _) in enumerate(caps):
            mask = np.zeros((INTRINSICS["height"], INTRINSICS["width"]), np.uint8)
            _, pixel = object_points(i)
            mask[pixel[:, 0], pixel[:, 1]] = 255
            cv2.imwrite(str(out.dir / "masks" / f"{capture}.png"), mask)

    segment = artifacts.produce(cfg, "segment", config={"fake": 1}, inputs={"ingest": ingest}, build=build_segment)

    def build_features(out):
        X = rng.normal(size=(len(caps), n_columns()))
        np.savez(out.dir / "features.npz", X=X, captures=np.array([c for c, _ in caps]), columns=np.array(column_names()))
        group_table().to_csv(out.dir / "groups.csv", index=False)
        pd.DataFrame([{"capture": c, "object": o, **dict(zip(AFFORDANCES, LABELS[o]))} for c, o in caps]).to_csv(
            out.dir / "labels.csv", index=False
        )
        (out.dir / "intrinsics.json").write_text(json.dumps(INTRINSICS))
        (out.dir / "codes").mkdir()
        for i, (capture, _) in enumerate(caps):
            xyz, pixel = object_points(i)
            np.savez(out.dir / "codes" / f"{capture}.npz", pixel=pixel, xyz=xyz, **point_codes(pixel))

    features = artifacts.produce(cfg, "features", config={"fake": 1}, inputs={"segment": segment}, build=build_features)

    def build_train(out):
        (out.dir / "models").mkdir()
        rows = []
        for affordance in TRAINED:
            L = transforms_for(affordance, rng)
            train_masks = np.array([rng.permutation(len(caps)) < 7 for _ in range(N_SPLITS)])
            np.savez(out.dir / "models" / f"{affordance}.npz", L=L, c=np.ones(N_SPLITS), lam=np.full(N_SPLITS, 0.1),
                     train=train_masks,
                     scaler_mean=np.zeros((N_SPLITS, n_columns())), scaler_scale=np.ones((N_SPLITS, n_columns())), cv_f1=np.full(N_SPLITS, 0.7))
            rows += [{"affordance": affordance, "split": s, "status": "ok", "f1": 0.7, "accuracy": 0.8} for s in range(N_SPLITS)]
        rows.append({"affordance": "spraying", "split": -1, "status": "too few positives", "f1": np.nan, "accuracy": np.nan})
        pd.DataFrame(rows).to_csv(out.dir / "results.csv", index=False)
        # train's own affordance order (here reversed against labels.csv): analysis stages follow it
        np.savez(out.dir / "splits.npz", train=np.ones((len(AFFORDANCES), N_SPLITS, len(caps)), bool),
                 captures=np.array([c for c, _ in caps]), affordances=np.array(AFFORDANCES[::-1]))

    train = artifacts.produce(cfg, "train", config={"fake": 1}, inputs={"features": features}, build=build_train)

    def build_evaluate(out):
        table = ("| Affordance | kNN | LMCA-R |\n|:--|:--|:--|\n| Rolling (3,7) | 0.50 (60.0) | **0.70 (80.0)** 40% |\n"
                 "| **Average** | 0.50 (60.0) | **0.70 (80.0)** 40% |\n")
        for name in ("table1", "paper_comparison", "ablation"):
            (out.dir / f"{name}.md").write_text(table)
            (out.dir / f"{name}.csv").write_text("affordance,knn,lmca_r\nrolling,0.5,0.7\n")
            (out.dir / f"{name}.tex").write_text("\\begin{tabular}{ll}\\end{tabular}\n")

    evaluate = artifacts.produce(cfg, "evaluate", config={"fake": 1}, inputs={"train": train, "features": features}, build=build_evaluate)
    return {"synth": synth, "ingest": ingest, "segment": segment, "features": features, "train": train, "evaluate": evaluate, "outputs": outputs}


def compose(stage: str, outputs: Path, overrides: list[str] | None = None):
    from hydra import compose as hydra_compose, initialize_config_dir

    from affordlearn.stages._common import CONF_DIR

    with initialize_config_dir(CONF_DIR, version_base="1.3"):
        return hydra_compose(stage, overrides=[f"outputs_root={outputs}", *(overrides or [])])
