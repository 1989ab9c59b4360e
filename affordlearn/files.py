"""The artifact file contract: the one reader and the one writer of every file a stage hands on.

Every file that one stage writes and another stage reads is written and read here, and nowhere
else, so its format (array names, dtypes, columns, checks) is stated once; docs/ARCHITECTURE.md
describes the same formats in prose. Files that only a person reads (figures, Markdown tables,
logs) are written by their stage.

A reader raises :class:`AffordlearnError` naming the file when it is malformed.
"""

from __future__ import annotations

import csv
import json
import logging
from pathlib import Path
from typing import Any, Iterable, Sequence

import numpy as np
import pandas as pd

from affordlearn.capture.io import save_npz
from affordlearn.errors import AffordlearnError
from affordlearn.features.groups import FeatureGroup, validate_groups

log = logging.getLogger("affordlearn")

#: Label-file columns that are not affordances.
META_COLUMNS = ("capture", "object", "category", "material")


# --------------------------------------------------------------------------------------------
# ingest: index.csv, dataset.json, affordances.json

INDEX_COLUMNS = [
    "capture", "object", "rgb", "depth", "rgb_sha256", "depth_sha256",
    "width", "height", "rgb_bytes", "depth_bytes",
]


def write_index(folder: Path, rows: list[dict[str, Any]], affordances: list[str], root: Path,
                extra: Sequence[str] = ()) -> None:
    """``index.csv`` (one row per capture), ``affordances.json`` and ``dataset.json``.

    ``extra``: optional columns after the fixed ones (``mask``, a capture's own camera
    ``fx, fy, cx, cy, depth_scale``), empty where a row has none.
    """
    with open(folder / "index.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=INDEX_COLUMNS + list(extra) + affordances, restval="")
        writer.writeheader()
        writer.writerows(rows)
    (folder / "affordances.json").write_text(json.dumps(affordances, indent=2))
    (folder / "dataset.json").write_text(json.dumps({"root": str(root)}, indent=2))


def dataset_root(ingest) -> Path:
    """The dataset root that the paths of ``index.csv`` are relative to (``dataset.json``)."""
    path = ingest.file("dataset.json")
    try:
        return Path(json.loads(path.read_text())["root"])
    except (json.JSONDecodeError, KeyError, TypeError) as err:
        raise AffordlearnError(f"{path}: expected {{\"root\": path}} ({err})") from err


def read_index(ingest) -> tuple[list[dict[str, str]], Path]:
    """Rows of the ingest artifact's index.csv and the dataset root they are relative to."""
    root = dataset_root(ingest)
    with open(ingest.file("index.csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    return rows, root


def read_affordances(ingest) -> list[str]:
    """The dataset's affordance names in label-column order (``affordances.json``)."""
    return json.loads(ingest.file("affordances.json").read_text())


# --------------------------------------------------------------------------------------------
# segment: points/<capture>.npz, segments.csv

SEGMENT_COLUMNS = [
    "capture", "object", "n_points", "n_filled", "extent_x", "extent_y", "extent_z",
    "box_long", "box_mid", "box_short", "table_points", "mask_source", "chosen", "rejected",
]


def write_points(folder: Path, capture: str, xyz: np.ndarray, pixel: np.ndarray, plane: np.ndarray,
                 filled: np.ndarray) -> None:
    save_npz(folder / "points" / f"{capture}.npz", xyz=xyz, pixel=pixel, plane=plane, filled=filled)


def points_path(segment, capture: str) -> Path:
    return segment.path / "points" / f"{capture}.npz"


def read_points(path: str | Path, names: Sequence[str] = ("xyz", "pixel", "plane")) -> tuple[np.ndarray, ...]:
    """The named arrays of one ``points/<capture>.npz`` (KeyError/OSError/ValueError propagate)."""
    with np.load(path, allow_pickle=False) as data:
        return tuple(data[name] for name in names)


def read_mask(segment, capture: str) -> np.ndarray:
    """``masks/<capture>.png`` as a bool image (the depth image's size): the segmented object."""
    import cv2

    path = segment.path / "masks" / f"{capture}.png"
    image = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
    if image is None:
        raise AffordlearnError(f"{path}: missing or not a PNG")
    return image > 0


def write_segments(folder: Path, table: list[dict[str, Any]]) -> None:
    with open(folder / "segments.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=SEGMENT_COLUMNS)
        writer.writeheader()
        writer.writerows(table)


def read_segmented(segment) -> list[str]:
    """The captures that segment kept, in its order (``segments.csv``)."""
    with open(segment.file("segments.csv"), newline="") as f:
        return [r["capture"] for r in csv.DictReader(f)]


# --------------------------------------------------------------------------------------------
# features: features.npz, groups.csv, labels.csv, cnn.npz, codes/<capture>.npz, codebooks.npz

def write_feature_matrix(folder: Path, X: np.ndarray, captures, columns) -> None:
    """``features.npz``: X, captures, columns."""
    save_npz(folder / "features.npz", X=X, captures=np.array(captures, dtype=str),
             columns=np.array(columns, dtype=str))


def write_features(folder: Path, X: np.ndarray, captures: list[str], columns: list[str], groups: Iterable) -> None:
    """``features.npz`` (X, captures, columns) and ``groups.csv`` (group, start, stop, width, point_based)."""
    write_feature_matrix(folder, X, captures, columns)
    with open(folder / "groups.csv", "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["group", "start", "stop", "width", "point_based"])
        for g in groups:
            writer.writerow([g.name, g.start, g.stop, g.width, int(g.point_based)])


def write_labels(folder: Path, captures: list[str], objects: list[str], affordances: list[str],
                 values: list[list[int]]) -> None:
    """``labels.csv``: capture, object, one 0/1 column per affordance."""
    with open(folder / "labels.csv", "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["capture", "object", *affordances])
        for name, obj, row in zip(captures, objects, values):
            writer.writerow([name, obj, *row])


def read_feature_matrix(features) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(X, captures, columns) of ``features.npz``, checked for shape and finiteness."""
    path = features.file("features.npz")
    with np.load(path, allow_pickle=False) as npz:
        missing = {"X", "captures", "columns"} - set(npz.files)
        if missing:
            raise AffordlearnError(f"{path}: missing arrays {sorted(missing)}")
        X = np.asarray(npz["X"], dtype=np.float64)
        captures = np.asarray(npz["captures"]).astype(str)
        columns = np.asarray(npz["columns"]).astype(str)
    if X.ndim != 2 or X.shape[0] != captures.size or X.shape[1] != columns.size:
        raise AffordlearnError(f"{path}: X has shape {X.shape} but {captures.size} captures and {columns.size} columns")
    if not np.all(np.isfinite(X)):
        raise AffordlearnError(f"{path}: X holds {int(np.sum(~np.isfinite(X)))} non-finite values")
    return X, captures, columns


def load_features(features) -> tuple[np.ndarray, np.ndarray, np.ndarray, pd.DataFrame]:
    """(X, captures, columns, labels) with the labels' rows in the order of ``captures``."""
    X, captures, columns = read_feature_matrix(features)
    labels_path = features.file("labels.csv")
    labels = pd.read_csv(labels_path, dtype={"capture": str, "object": str})
    for required in ("capture", "object"):
        if required not in labels.columns:
            raise AffordlearnError(f"{labels_path}: no '{required}' column")
    labels = labels.set_index("capture")
    absent = [c for c in captures if c not in labels.index]
    if absent:
        raise AffordlearnError(f"{labels_path}: no labels for {len(absent)} captures, e.g. {absent[0]}")
    return X, captures, columns, labels.loc[captures].reset_index()


def read_columns(features) -> np.ndarray:
    """Column names of the feature matrix (``features.npz['columns']``)."""
    path = features.file("features.npz")
    with np.load(path, allow_pickle=False) as data:
        if "columns" not in data:
            raise AffordlearnError(f"{path}: no 'columns' array")
        return np.asarray(data["columns"]).astype(str)


def affordance_columns(labels: pd.DataFrame) -> list[str]:
    """Label columns that are affordances: everything but capture/object/category/material."""
    return [c for c in labels.columns if c not in META_COLUMNS]


def read_labels(features) -> tuple[pd.DataFrame, list[str]]:
    """``labels.csv`` of the features artifact as a DataFrame, and its affordance column names in order."""
    path = features.file("labels.csv")
    labels = pd.read_csv(path)
    for column in ("capture", "object"):
        if column not in labels.columns:
            raise AffordlearnError(f"{path}: missing column '{column}'")
    labels["capture"] = labels["capture"].astype(str)
    labels["object"] = labels["object"].astype(str)
    return labels, affordance_columns(labels)


def group_column(labels: pd.DataFrame, group_by: str | None, labels_path: Path, key: str) -> np.ndarray | None:
    """The group of every capture: labels.csv's ``group_by`` column as text (``key``: the config key
    that named it, for the message), or None when ``group_by`` is null, "" or "capture" (each capture
    its own group)."""
    if group_by in (None, "", "capture"):
        return None
    if group_by not in labels.columns:
        raise AffordlearnError(f"{labels_path}: {key}={group_by} but the training captures have no such column")
    return labels[group_by].astype(str).to_numpy()


def binary_labels(labels: pd.DataFrame, affordance: str, labels_path: Path) -> np.ndarray:
    """One affordance's label column as booleans; anything but 0/1 is an error naming the file."""
    values = pd.to_numeric(labels[affordance], errors="coerce").to_numpy()
    if np.any(~np.isin(values, (0, 1))):
        raise AffordlearnError(f"{labels_path}: column '{affordance}' must hold only 0/1")
    return values.astype(bool)


def read_groups(features, n_columns: int | None = None) -> list[FeatureGroup]:
    """The feature groups of a features artifact (``groups.csv``), checked to tile the columns."""
    path = features.file("groups.csv")
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
        groups = [
            FeatureGroup(r["group"], int(r["start"]), int(r["stop"]),
                         str(r.get("point_based", "0")).strip() in ("1", "True", "true"))
            for r in rows
        ]
    except (KeyError, ValueError) as err:
        raise AffordlearnError(f"{path}: expected columns group,start,stop,width,point_based ({err})") from err
    if not groups:
        raise AffordlearnError(f"{path}: no feature groups")
    try:
        validate_groups(groups, groups[-1].stop if n_columns is None else n_columns)
    except ValueError as err:
        raise AffordlearnError(f"{path}: {err}") from err
    return groups


def write_cnn(folder: Path, embeddings: np.ndarray, captures: list[str]) -> None:
    save_npz(folder / "cnn.npz", E=embeddings.astype(np.float32), captures=np.array(captures, dtype=str))


def load_cnn(features, captures: np.ndarray) -> np.ndarray | None:
    """The CNN embedding in the order of ``captures``, or None when the features stage had no model."""
    path = features.path / "cnn.npz"
    if not path.exists():
        return None
    with np.load(path, allow_pickle=False) as npz:
        E = np.asarray(npz["E"], dtype=np.float64)
        cnn_captures = np.asarray(npz["captures"]).astype(str)
    position = {c: i for i, c in enumerate(cnn_captures)}
    missing = [c for c in captures if c not in position]
    if missing:
        raise AffordlearnError(f"{path}: no CNN embedding for {len(missing)} captures, e.g. {missing[0]}")
    return E[[position[c] for c in captures]]


def write_codes(folder: Path, capture: str, pixel: np.ndarray, xyz: np.ndarray, codes: dict[str, np.ndarray]) -> None:
    """``codes/<capture>.npz``: per point ``pixel``, ``xyz`` and one code array per point-based group."""
    save_npz(folder / "codes" / f"{capture}.npz", pixel=pixel, xyz=xyz, **codes)


def codes_path(features, capture: str) -> Path:
    return features.path / "codes" / f"{capture}.npz"


def read_codes(features, capture: str, point_groups: Sequence[str]) -> dict[str, np.ndarray] | str:
    """``xyz`` (and ``pixel``, when written) and the codes of ``point_groups`` of one capture, or the
    reason they cannot be used."""
    path = codes_path(features, capture)
    if not path.is_file():
        return f"{path}: no per-point codes"
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: np.asarray(data[k]) for k in ("xyz", *point_groups, *(["pixel"] if "pixel" in data else []))}
    except (KeyError, ValueError, OSError) as err:
        return f"{path}: cannot read xyz and codes of {', '.join(point_groups)} ({err})"
    n = arrays["xyz"].shape[0]
    if arrays["xyz"].shape != (n, 3) or any(arrays[g].shape != (n,) for g in point_groups):
        return f"{path}: xyz and code arrays have inconsistent shapes"
    if n == 0:
        return f"{path}: no points"
    return arrays


def save_codebooks(path: Path, books: dict[str, np.ndarray]) -> None:
    save_npz(path, names=np.array(sorted(books), dtype=str), **{k: books[k] for k in sorted(books)})


def load_codebooks(path: Path) -> dict[str, np.ndarray]:
    try:
        with np.load(path, allow_pickle=False) as data:
            return {str(name): np.asarray(data[str(name)], dtype=np.float64) for name in data["names"]}
    except (OSError, ValueError, KeyError) as err:
        raise AffordlearnError(f"{path}: not a readable codebook file ({err})") from None


def read_intrinsics(artifact) -> dict:
    """``intrinsics.json`` of an artifact (ingest or features), checked to hold fx, fy, cx, cy."""
    path = artifact.file("intrinsics.json")
    try:
        intrinsics = json.loads(path.read_text())
        for key in ("fx", "fy", "cx", "cy"):
            float(intrinsics[key])
    except (json.JSONDecodeError, KeyError, TypeError, ValueError) as err:
        raise AffordlearnError(f"{path}: expected JSON with fx, fy, cx, cy ({err})") from err
    return intrinsics


# --------------------------------------------------------------------------------------------
# train: models/<affordance>.npz, splits.npz, results.csv, predictions.csv

RESULT_COLUMNS = ["affordance", "split", "status", "f1", "accuracy", "precision", "recall",
                  "frac_nonzero", "c", "lam", "cv_f1", "n_train_pos", "n_train_neg", "n_test_pos", "n_test_neg"]
PREDICTION_COLUMNS = ["affordance", "split", "capture", "y_true", "y_pred"]


def model_path(train, affordance: str) -> Path:
    return train.path / "models" / f"{affordance}.npz"


def write_model(folder: Path, affordance: str, arrays: dict[str, np.ndarray]) -> None:
    """``models/<affordance>.npz`` (array names in docs/ARCHITECTURE.md)."""
    np.savez_compressed(folder / "models" / f"{affordance}.npz", **arrays)


def read_model(train, affordance: str, names: Sequence[str]) -> dict[str, np.ndarray] | None:
    """The named arrays of one affordance's model file, or None when it has none (not trainable)."""
    path = model_path(train, affordance)
    if not path.is_file():
        return None
    try:
        with np.load(path, allow_pickle=False) as npz:
            missing = set(names) - set(npz.files)
            if missing:
                raise AffordlearnError(f"{path}: missing arrays {sorted(missing)}")
            return {k: npz[k] for k in names}
    except (ValueError, OSError) as err:
        raise AffordlearnError(f"{path}: cannot read ({err})") from err


def read_models(train, affordances: Sequence[str], names: Sequence[str],
                captures: np.ndarray | None = None) -> dict[str, dict[str, np.ndarray]]:
    """affordance -> the named arrays of its model file, for each affordance that has one; with
    ``captures`` each file's ``captures`` array must equal them (the features it was trained on)."""
    models = {}
    for affordance in affordances:
        model = read_model(train, affordance, names)
        if model is None:
            continue
        if captures is not None and not np.array_equal(model["captures"].astype(str), captures):
            raise AffordlearnError(f"{model_path(train, affordance)}: captures differ from the features it names")
        models[affordance] = model
    return models


def load_transforms(train, affordance: str, n_columns: int) -> np.ndarray | None:
    """The 25 x d x D transforms of one affordance, or None when it has no model file.

    Splits whose transform contains NaN or infinity are dropped (with a warning); a malformed
    file is an error naming it.
    """
    path = model_path(train, affordance)
    if not path.is_file():
        return None
    try:
        with np.load(path, allow_pickle=False) as data:
            transforms = np.asarray(data["L"], dtype=np.float64)
    except (KeyError, ValueError, OSError) as err:
        raise AffordlearnError(f"{path}: cannot read array 'L' ({err})") from err
    if transforms.ndim == 2:
        transforms = transforms[None]
    if transforms.ndim != 3 or transforms.shape[2] != n_columns:
        raise AffordlearnError(f"{path}: L has shape {transforms.shape}, expected (n_splits, d, {n_columns})")
    finite = np.isfinite(transforms).all(axis=(1, 2))
    if not finite.all():
        log.warning("%s: dropping %d split(s) with non-finite L", path, int((~finite).sum()))
    return transforms[finite]


def write_splits(folder: Path, train: np.ndarray, fold: np.ndarray, affordances: list[str], captures: np.ndarray) -> None:
    """``splits.npz``: train masks A x S x N, CV folds A x S x N, the affordances and captures."""
    np.savez_compressed(folder / "splits.npz", train=train, fold=fold,
                        affordances=np.asarray(affordances), captures=captures)


def train_affordances(train, fallback: list[str]) -> list[str]:
    """The affordances train was asked to learn, in its order (``splits.npz['affordances']``).

    Falls back to ``fallback`` (the label columns of the features artifact) for a train
    artifact that does not record them.
    """
    path = train.path / "splits.npz"
    if path.is_file():
        try:
            with np.load(path, allow_pickle=False) as data:
                if "affordances" in data:
                    return [str(a) for a in np.asarray(data["affordances"]).astype(str)]
        except (ValueError, OSError) as err:
            raise AffordlearnError(f"{path}: cannot read ({err})") from err
    return list(fallback)


def write_results(folder: Path, rows: list[dict[str, Any]], prediction_rows: list[dict[str, Any]]) -> pd.DataFrame:
    """``results.csv`` (one row per affordance and split) and ``predictions.csv`` (test predictions)."""
    results = pd.DataFrame(rows).reindex(columns=RESULT_COLUMNS)
    results.to_csv(folder / "results.csv", index=False, float_format="%.6g")
    pd.DataFrame(prediction_rows, columns=PREDICTION_COLUMNS).to_csv(
        folder / "predictions.csv", index=False, quoting=csv.QUOTE_MINIMAL)
    return results


def read_results(train) -> pd.DataFrame:
    """``results.csv`` of a train artifact."""
    path = train.file("results.csv")
    results = pd.read_csv(path)
    missing = {"affordance", "split", "status"} - set(results.columns)
    if missing:
        raise AffordlearnError(f"{path}: missing columns {sorted(missing)}")
    return results


# --------------------------------------------------------------------------------------------
# evaluate: per_split.csv, table1.csv

def write_per_split(folder: Path, per_split: pd.DataFrame) -> None:
    """``per_split.csv``: one row per (affordance, split, method) with its scores and PCA p."""
    per_split.to_csv(folder / "per_split.csv", index=False, float_format="%.6g")


# --------------------------------------------------------------------------------------------
# evaluate, transfer, predict: fitted/<method>/<affordance>.npz (evaluation/methods.py's states)

def fitted_path(artifact_dir: Path, method: str, affordance: str) -> Path:
    return Path(artifact_dir) / "fitted" / method / f"{affordance}.npz"


def write_fitted(folder: Path, method: str, affordance: str, states: dict[int, dict[str, np.ndarray]]) -> None:
    """``fitted/<method>/<affordance>.npz``: each split's fitted state, arrays named ``s<split>.<name>``."""
    path = fitted_path(folder, method, affordance)
    path.parent.mkdir(parents=True, exist_ok=True)
    save_npz(path, **{f"s{split}.{name}": value for split, state in sorted(states.items())
                      for name, value in state.items()})


def read_fitted(artifact, method: str, affordance: str) -> dict[int, dict[str, np.ndarray]] | None:
    """split -> fitted state of one (method, affordance), or None when the artifact has no such file."""
    path = fitted_path(artifact.path, method, affordance)
    if not path.is_file():
        return None
    states: dict[int, dict[str, np.ndarray]] = {}
    try:
        with np.load(path, allow_pickle=False) as npz:
            for key in npz.files:
                split, _, name = key.partition(".")
                if not split.startswith("s") or not split[1:].isdigit() or not name:
                    raise AffordlearnError(f"{path}: array {key!r} is not named s<split>.<name>")
                states.setdefault(int(split[1:]), {})[name] = npz[key]
    except (ValueError, OSError) as err:
        raise AffordlearnError(f"{path}: cannot read ({err})") from err
    return dict(sorted(states.items()))


#: The tables the reporting code (report, seeds, readme-tables) reads from other stages' artifacts.
TABLES = ("table1.csv", "ablation.csv", "group_weights.csv", "divergences.csv", "rendered.csv", "lift.csv",
          "transfer.csv", "leave_one_object_out.csv", "seeds.csv")


def read_table(artifact, name: str, optional: bool = False, **read_csv: Any) -> pd.DataFrame | None:
    """The table ``name`` (one of :data:`TABLES`) of ``artifact``; ``optional``: None when it has none
    (e.g. ``ablation.csv`` of an evaluate run without ``ablation=true``)."""
    if name not in TABLES:
        raise ValueError(f"{name}: not a table of the file contract ({', '.join(TABLES)})")
    path = artifact.path / name
    if optional and not path.is_file():
        return None
    return pd.read_csv(artifact.file(name), **read_csv)

