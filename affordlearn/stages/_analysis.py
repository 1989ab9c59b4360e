"""File handling shared by the analysis stages (select, associate, project, report).

Reading the train and features artifacts, collecting an artifact's provenance, and saving
figures with fixed metadata.
"""

from __future__ import annotations

import csv
import logging
from collections import deque
from pathlib import Path
from typing import Iterable

import numpy as np

from affordlearn import artifacts
from affordlearn.analysis.selection import FeatureGroup, validate_groups
from affordlearn.errors import AffordlearnError

log = logging.getLogger("affordlearn.analysis")

#: PNG carries no timestamp; PDF gets a fixed producer and no creation date, so reruns are byte-identical.
PDF_METADATA = {"CreationDate": None, "ModDate": None, "Producer": "affordlearn", "Creator": "affordlearn"}
PNG_METADATA = {"Software": "affordlearn"}


def provenance_chain(outputs_root: str | Path, roots: Iterable[artifacts.Artifact]) -> list[artifacts.Artifact]:
    """Every artifact reachable from ``roots`` through manifest inputs (roots included), deduplicated."""
    found: dict[tuple[str, str], artifacts.Artifact] = {}
    queue = deque(roots)
    while queue:
        current = queue.popleft()
        ident = (current.stage, current.key)
        if ident in found:
            continue
        found[ident] = current
        for ref in (current.manifest.get("inputs") or {}).values():
            if (ref.get("stage"), ref.get("key")) not in found:
                try:
                    queue.append(artifacts.load_reference(outputs_root, ref))
                except AffordlearnError as err:
                    log.warning("provenance: %s", err)
    return list(found.values())


def read_groups(features: artifacts.Artifact, n_columns: int | None = None) -> list[FeatureGroup]:
    """The feature groups of a features artifact (``groups.csv``), checked to tile the columns."""
    path = features.file("groups.csv")
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
        groups = [
            FeatureGroup(r["group"], int(r["start"]), int(r["stop"]), str(r.get("point_based", "0")).strip() in ("1", "True", "true"))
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


def read_columns(features: artifacts.Artifact) -> np.ndarray:
    """Column names of the feature matrix (``features.npz['columns']``)."""
    path = features.file("features.npz")
    with np.load(path, allow_pickle=False) as data:
        if "columns" not in data:
            raise AffordlearnError(f"{path}: no 'columns' array")
        return np.asarray(data["columns"]).astype(str)


def read_labels(features: artifacts.Artifact):
    """``labels.csv`` of the features artifact as a DataFrame, and its affordance column names in order."""
    import pandas as pd

    path = features.file("labels.csv")
    labels = pd.read_csv(path)
    for column in ("capture", "object"):
        if column not in labels.columns:
            raise AffordlearnError(f"{path}: missing column '{column}'")
    labels["capture"] = labels["capture"].astype(str)
    labels["object"] = labels["object"].astype(str)
    affordances = [c for c in labels.columns if c not in ("capture", "object", "category", "material")]
    return labels, affordances


def train_affordances(train: artifacts.Artifact, fallback: list[str]) -> list[str]:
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


def load_transforms(train: artifacts.Artifact, affordance: str, n_columns: int) -> np.ndarray | None:
    """The 25 x d x D transforms of one affordance, or None when it has no model file.

    Splits whose transform contains NaN or infinity are dropped (with a warning); a malformed
    file is an error naming it.
    """
    path = train.path / "models" / f"{affordance}.npz"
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


def trained_affordances(train: artifacts.Artifact, affordances: list[str], n_columns: int, out: artifacts.Staging) -> dict[str, np.ndarray]:
    """Transforms of every affordance that has a model.

    Affordances without a model were not trainable (train recorded why); they are listed in the
    manifest note ``not_trained`` rather than counted as errors of this stage.
    """
    result, not_trained = {}, []
    for affordance in train_affordances(train, affordances):
        transforms = load_transforms(train, affordance, n_columns)
        if transforms is None:
            not_trained.append(affordance)
        elif transforms.shape[0] == 0:
            out.skip(affordance, "every split's transform is non-finite")
        else:
            result[affordance] = transforms
    if not_trained:
        out.log.warning("no model for %s in train artifact %s (not trainable): left out", ", ".join(not_trained), train.key)
    out.note("not_trained", not_trained)
    if not result:
        raise AffordlearnError(f"{train.path / 'models'}: no usable model for any affordance")
    return result


def save_figure(fig, stem: Path, formats: Iterable[str] = ("png", "pdf"), dpi: int = 150) -> list[Path]:
    """Save a matplotlib figure as ``stem.<fmt>`` for each format, byte-identical across reruns."""
    stem.parent.mkdir(parents=True, exist_ok=True)
    written = []
    for fmt in formats:
        path = stem.with_suffix(f".{fmt}")
        if fmt == "pdf":
            fig.savefig(path, format="pdf", metadata=PDF_METADATA)
        elif fmt == "png":
            fig.savefig(path, format="png", dpi=dpi, metadata=PNG_METADATA)
        elif fmt == "svg":
            import matplotlib

            with matplotlib.rc_context({"svg.hashsalt": "affordlearn"}):
                fig.savefig(path, format="svg", metadata={"Date": None})
        else:
            raise AffordlearnError(f"unsupported figure format '{fmt}' (png, pdf, svg)")
        written.append(path)
    return written
