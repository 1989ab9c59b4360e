"""``affordlearn project``: where on each object the selected point features lie (Fig. 5).

Inputs follow the manifest chain train -> features -> segment -> ingest, so the per-point codes
and colour images are those the transforms were trained on. For each affordance the mean
normalised column magnitudes of the point-based groups give a weight per bin/codeword; each
object point's importance is the sum of its bins' weights, divided by the maximum over the
object, and drawn blue (0) to red (max) over the dimmed colour image.

On a synthetic dataset (its ``truth/`` has per-pixel part labels) the figures are also measured:
for each part-bound affordance (``project.part_bound``) the lift is the share of the importance on
the afforded part divided by that part's share of the object's points, computed with each split's
own transform on that split's positive test captures, averaged per capture, then per object, and
given with a bootstrap interval over objects (``lift.{csv,md}``, ``figures/lift.png``).

With ``inputs.predict=<key>`` the maps are of a predict artifact's new captures: the transforms
are those of its model (its ``train`` input), the codes and colour images those of its new
captures (its ``features`` input, then that one's segment and ingest). New captures need no
labels, so every trained affordance is drawn on every new object, each by its view with the most
points; there is no lift (it is measured on the train artifact's own test captures).
"""

from __future__ import annotations


import cv2
import numpy as np
import pandas as pd

from affordlearn import artifacts, files
from affordlearn.analysis import figures
from affordlearn.analysis.projection import (bootstrap_mean_interval, normalise_by_max, part_lift,
                                             point_group_weights, point_importance)
from affordlearn.analysis.render import render_importance
from affordlearn.analysis.selection import column_magnitudes, mean_normalised_weights
from affordlearn.evaluation.tables import Cell, write_table
from affordlearn.errors import AffordlearnError
from affordlearn.files import read_codes, read_columns, read_groups, read_intrinsics, read_labels
from affordlearn.stages._analysis import save_figure, trained_affordances
from affordlearn.text import display_name
from affordlearn.stages._common import hydra_stage


def _colour_paths(ingest: artifacts.Artifact) -> dict[str, str]:
    """capture -> absolute path of its colour image (``index.csv`` rgb relative to the dataset root)."""
    rows, root = files.read_index(ingest)
    if rows and not {"capture", "rgb"} <= set(rows[0]):
        raise AffordlearnError(f"{ingest.path / 'index.csv'}: missing column capture or rgb")
    return {r["capture"]: str(root / r["rgb"]) for r in rows}


class _Codes:
    """Per-point codes of the features artifact, loaded on demand and checked once."""

    def __init__(self, features: artifacts.Artifact, point_groups: list[str]):
        self.features = features
        self.point_groups = point_groups
        self._cache: dict[str, dict[str, np.ndarray] | str] = {}

    def get(self, capture: str) -> dict[str, np.ndarray] | str:
        """The arrays of one capture, or the reason they cannot be used."""
        if capture not in self._cache:
            self._cache[capture] = read_codes(self.features, capture, self.point_groups)
        return self._cache[capture]

    def n_points(self, capture: str) -> int:
        arrays = self.get(capture)
        return 0 if isinstance(arrays, str) else arrays["xyz"].shape[0]


def choose_captures(labels: pd.DataFrame, affordance: str, n_objects: int, rng: np.random.Generator, n_points) -> list[tuple[str, str]]:
    """(object, capture) pairs: ``n_objects`` random positive objects, each by its capture with most points.

    Objects without a usable capture are passed over, so fewer than ``n_objects`` come back
    only when the affordance has fewer usable positive objects.
    """
    positives = labels[labels[affordance] == 1]
    objects = sorted(positives["object"].unique())
    chosen = []
    for obj in rng.permutation(np.array(objects, dtype=object)):
        view = _fullest_view(positives.loc[positives["object"] == obj, "capture"], n_points)
        if view is None:
            continue
        chosen.append((str(obj), view))
        if len(chosen) == n_objects:
            break
    return chosen


def every_object(labels: pd.DataFrame, n_points) -> list[tuple[str, str]]:
    """(object, capture) pairs: every object with a usable capture, by its view with most points."""
    chosen = []
    for obj in sorted(labels["object"].unique()):
        view = _fullest_view(labels.loc[labels["object"] == obj, "capture"], n_points)
        if view is not None:
            chosen.append((str(obj), view))
    return chosen


def _fullest_view(captures, n_points) -> str | None:
    """The capture with most points (the first in name order on a tie), None when none has any."""
    views = sorted(captures)
    counts = [n_points(c) for c in views]
    return views[int(np.argmax(counts))] if max(counts, default=0) > 0 else None


class _PartTruth:
    """Per-pixel part labels of a synth artifact's ``truth/`` (depth frame), loaded on demand."""

    def __init__(self, synth: artifacts.Artifact):
        names_path = synth.file("truth/part_names.csv")
        truth_path = synth.file("truth/truth.csv")
        try:
            names = pd.read_csv(names_path)
            self.label_of = {str(n): int(k) - 1 for k, n in zip(names["label"], names["part"]) if int(k) > 0}
            truth = pd.read_csv(truth_path, dtype={"capture": str, "parts": str})
            self.paths = {c: synth.path / p for c, p in zip(truth["capture"], truth["parts"])}
        except (KeyError, ValueError) as err:
            raise AffordlearnError(f"{names_path} / {truth_path}: expected columns label,part / capture,parts ({err})") from err
        self._cache: dict[str, np.ndarray | None] = {}

    def labels_at(self, capture: str, pixel: np.ndarray) -> np.ndarray | None:
        """The part label (PART_NAMES index, -1 off the object) at each point's (row, col) pixel."""
        if capture not in self._cache:
            path = self.paths.get(capture)
            image = cv2.imread(str(path), cv2.IMREAD_UNCHANGED) if path is not None else None
            self._cache[capture] = None if image is None else image.astype(np.int16) - 1
        image = self._cache[capture]
        if image is None:
            return None
        rows = np.clip(pixel[:, 0].astype(np.int64), 0, image.shape[0] - 1)
        cols = np.clip(pixel[:, 1].astype(np.int64), 0, image.shape[1] - 1)
        return image[rows, cols]


def part_truth(outputs_root, ingest: artifacts.Artifact) -> _PartTruth | None:
    """The part labels of the synth artifact the ingest indexed, or None (real data, or a synth without them)."""
    try:
        synth = artifacts.upstream(outputs_root, ingest, "synth")
    except AffordlearnError:
        return None
    if not (synth.path / "truth" / "part_names.csv").is_file():
        return None
    return _PartTruth(synth)


def measure_lift(affordance: str, parts: list[str], train: artifacts.Artifact, feature_captures: np.ndarray,
                 labels: pd.DataFrame, groups, point_groups: list[str], codes: "_Codes", truth: _PartTruth,
                 confidence: float, n_resamples: int, rng: np.random.Generator) -> dict:
    """One row of the lift table: each split's transform on its positive test captures."""
    row = {"affordance": affordance, "parts": " or ".join(parts), "n_objects": 0, "n_captures": 0,
           "mass_share": np.nan, "point_share": np.nan, "lift": np.nan, "lift_low": np.nan, "lift_high": np.nan}
    unknown = [p for p in parts if p not in truth.label_of]
    if unknown:
        raise AffordlearnError(f"project.part_bound.{affordance}: unknown part(s) {', '.join(unknown)} "
                               f"(truth/part_names.csv lists {', '.join(truth.label_of)})")
    bound = {truth.label_of[p] for p in parts}
    path = files.model_path(train, affordance)
    model = files.read_model(train, affordance, ("L", "train"))
    if model is None:
        raise AffordlearnError(f"{path}: missing (the affordance has a transform)")
    L, train_masks = np.asarray(model["L"], dtype=np.float64), np.asarray(model["train"], dtype=bool)
    if train_masks.shape != (L.shape[0], len(feature_captures)):
        raise AffordlearnError(f"{path}: train masks {train_masks.shape} do not match {L.shape[0]} splits x "
                               f"{len(feature_captures)} captures")
    positive = set(labels.loc[labels[affordance] == 1, "capture"])
    object_of = dict(zip(labels["capture"], labels["object"]))
    per_capture: dict[str, list[tuple[float, float, float]]] = {}
    for split, transform in enumerate(L):
        if not np.isfinite(transform).all():
            continue
        weights = point_group_weights(mean_normalised_weights(column_magnitudes(transform[None])), groups)
        for c in feature_captures[~train_masks[split]]:
            if c not in positive:
                continue
            arrays = codes.get(c)
            if isinstance(arrays, str):
                continue
            pixel = arrays.get("pixel")
            part_labels = truth.labels_at(c, pixel) if pixel is not None else None
            if part_labels is None:
                continue
            importance = point_importance({g: arrays[g] for g in point_groups}, weights)
            mass, share, lift = part_lift(importance, part_labels, bound)
            if np.isfinite(lift):
                per_capture.setdefault(c, []).append((mass, share, lift))
    if not per_capture:
        row["status"] = f"no positive test capture shows a {row['parts']} part"
        return row
    by_object: dict[str, list[np.ndarray]] = {}
    for c, values in per_capture.items():
        by_object.setdefault(object_of[c], []).append(np.mean(values, axis=0))
    objects = np.array([np.mean(v, axis=0) for _, v in sorted(by_object.items())])
    low, high = bootstrap_mean_interval(objects[:, 2], confidence, n_resamples, rng)
    row.update(n_objects=len(objects), n_captures=len(per_capture), mass_share=float(objects[:, 0].mean()),
               point_share=float(objects[:, 1].mean()), lift=float(objects[:, 2].mean()), lift_low=low, lift_high=high,
               status="ok")
    return row


def lift_cells(frame: pd.DataFrame, confidence: float) -> tuple[list[str], list[list[Cell]]]:
    header = ["Affordance", "bound part", "objects (captures)", "importance share", "point share",
              f"lift [{confidence:.0%} interval]"]
    body = []
    for _, r in frame.iterrows():
        if r["status"] != "ok":
            body.append([Cell(display_name(r["affordance"])), Cell(r["parts"]), Cell(str(r["status"])), Cell(""),
                         Cell(""), Cell("")])
            continue
        interval = (f" [{r['lift_low']:.2f}, {r['lift_high']:.2f}]" if np.isfinite(r["lift_low"]) else " [one object]")
        body.append([Cell(display_name(r["affordance"])), Cell(r["parts"]),
                     Cell(f"{int(r['n_objects'])} ({int(r['n_captures'])})"), Cell(f"{r['mass_share']:.3f}"),
                     Cell(f"{r['point_share']:.3f}"),
                     Cell(f"{r['lift']:.2f}{interval}", bold=bool(np.isfinite(r["lift_low"]) and r["lift_low"] > 1))])
    return header, body


def run(cfg) -> artifacts.Artifact:
    outputs_root = cfg.outputs_root
    predict = artifacts.resolve_input(cfg, "predict") if cfg.inputs.predict else None
    if predict is None:
        train = artifacts.resolve_input(cfg, "train")
        features = artifacts.upstream(outputs_root, train, "features")
    else:
        train, features = (predicted_from(outputs_root, predict, name) for name in ("train", "features"))
        if cfg.inputs.train and str(cfg.inputs.train) != train.key:
            raise AffordlearnError(f"inputs.train={cfg.inputs.train}: predict artifact {predict.key} was made "
                                   f"with train artifact {train.key} (mixed inputs); pass one of them")
    segment = artifacts.upstream(outputs_root, features, "segment")
    ingest = artifacts.upstream(outputs_root, segment, "ingest")
    settings = cfg.project

    def build(out: artifacts.Staging) -> None:
        columns = read_columns(features)
        groups = read_groups(features, len(columns))
        labels, affordances = read_labels(features)
        if predict is not None:
            trained_on = artifacts.upstream(outputs_root, train, "features")
            if not np.array_equal(read_columns(trained_on), columns):
                raise AffordlearnError(f"{features.path / 'features.npz'}: columns differ from those of the "
                                       f"model's features {trained_on.key}")
            affordances = read_labels(trained_on)[1]  # the new captures need no labels
        intrinsics = read_intrinsics(features)
        colour_paths = _colour_paths(ingest)
        point_groups = [g.name for g in groups if g.point_based]
        if not point_groups:
            raise AffordlearnError(f"{features.path / 'groups.csv'}: no point-based groups to project")
        codes = _Codes(features, point_groups)
        new_objects = every_object(labels, codes.n_points) if predict is not None else None
        transforms = trained_affordances(train, affordances, len(columns), out)
        rendered: dict[str, list[str]] = {}
        weight_rows = []
        images_cache: dict[str, np.ndarray | None] = {}

        for index, (affordance, L) in enumerate(transforms.items()):
            weights = mean_normalised_weights(column_magnitudes(L))
            group_weights = point_group_weights(weights, groups)
            for name, w in group_weights.items():
                weight_rows += [{"affordance": affordance, "group": name, "bin": b, "weight": float(v)} for b, v in enumerate(w)]
            if not any(w.sum() > 0 for w in group_weights.values()):
                out.skip(affordance, "the transforms dropped every point-based feature: nothing to project")
                continue
            if predict is not None:
                chosen = new_objects
            elif affordance not in labels.columns:
                out.skip(affordance, f"{features.path / 'labels.csv'}: no label column, cannot pick positive objects")
                continue
            else:
                rng = np.random.default_rng([int(cfg.seed), index])
                chosen = choose_captures(labels, affordance, int(settings.objects_per_affordance), rng, codes.n_points)
            panel_images, captions = [], []
            for obj, capture in chosen:
                arrays = codes.get(capture)
                if capture not in images_cache:
                    path = colour_paths.get(capture)
                    image = cv2.imread(path, cv2.IMREAD_COLOR) if path else None
                    images_cache[capture] = None if image is None else cv2.cvtColor(image, cv2.COLOR_BGR2RGB)
                rgb = images_cache[capture]
                if rgb is None:
                    out.skip(f"{affordance}/{capture}", f"{colour_paths.get(capture, 'index.csv')}: colour image missing or unreadable")
                    continue
                try:
                    importance = normalise_by_max(point_importance({g: arrays[g] for g in point_groups}, group_weights))
                except ValueError as err:
                    out.skip(f"{affordance}/{capture}", f"{files.codes_path(features, capture)}: {err}")
                    continue
                image = render_importance(rgb, arrays["xyz"], importance, intrinsics,
                                          radius=settings.splat_radius, brightness=float(settings.brightness), margin=float(settings.margin),
                                          min_side_px=int(settings.min_side_px))
                (out.dir / "maps" / affordance).mkdir(parents=True, exist_ok=True)
                (out.dir / "importance" / affordance).mkdir(parents=True, exist_ok=True)
                cv2.imwrite(str(out.dir / "maps" / affordance / f"{capture}.png"), cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
                # Point order is that of the features artifact's codes/<capture>.npz (xyz, pixel live there).
                np.savez_compressed(out.dir / "importance" / affordance / f"{capture}.npz", importance=importance.astype(np.float32))
                panel_images.append(image)
                captions.append(f"{obj} ({capture})")
                rendered.setdefault(affordance, []).append(capture)
            if panel_images:
                save_figure(figures.importance_panel(affordance, panel_images, captions), out.dir / "figures" / affordance,
                            list(settings.formats), dpi=int(settings.dpi))
            if predict is None and len(panel_images) < int(settings.objects_per_affordance):
                out.log.warning("%s: rendered %d of %d objects (usable positive objects)", affordance, len(panel_images), int(settings.objects_per_affordance))

        truth = part_truth(outputs_root, ingest) if predict is None else None
        bound = {str(a): [str(p) for p in parts] for a, parts in (settings.get("part_bound") or {}).items()}
        if predict is not None:
            out.note("lift", "not measured on a predict artifact's new captures: it needs the train artifact's "
                     "test captures (run project on the train artifact)")
            out.note("captures", f"every new object of predict artifact {predict.key}, by its view with most points")
        elif truth is None:
            out.note("lift", "no synth part labels upstream (real data, or a synth artifact without truth/part_names.csv)")
        elif bound:
            confidence = float(settings.lift_confidence)
            feature_captures = files.read_feature_matrix(features)[1]
            lift_rows = []
            for index, affordance in enumerate(bound):
                if affordance not in transforms:
                    lift_rows.append({"affordance": affordance, "parts": " or ".join(bound[affordance]),
                                      "status": "not trained"})
                    continue
                rng = np.random.default_rng([int(cfg.seed), 5, index])
                lift_rows.append(measure_lift(affordance, bound[affordance], train, feature_captures, labels, groups,
                                              point_groups, codes, truth, confidence, int(settings.lift_bootstrap), rng))
            columns = ["affordance", "parts", "status", "n_objects", "n_captures", "mass_share", "point_share", "lift",
                       "lift_low", "lift_high"]
            lift = pd.DataFrame(lift_rows).reindex(columns=columns)
            write_table(out.dir, "lift", lift, lift_cells(lift, confidence))
            save_figure(figures.lift_plot(list(lift["affordance"]), list(lift["parts"]), lift["lift"].to_numpy(float),
                                          lift["lift_low"].to_numpy(float), lift["lift_high"].to_numpy(float), confidence),
                        out.dir / "figures" / "lift", ["png"], dpi=int(settings.dpi))
            out.count(lift_measured=int((lift["status"] == "ok").sum()))

        pd.DataFrame(weight_rows).to_csv(out.dir / "point_weights.csv", index=False, float_format="%.10g")
        pd.DataFrame([{"affordance": a, "capture": c} for a, cs in rendered.items() for c in cs]).to_csv(out.dir / "rendered.csv", index=False)
        out.count(affordances=len(rendered), maps=sum(len(v) for v in rendered.values()),
                  objects_per_affordance={a: len(v) for a, v in rendered.items()})
        out.note("point_groups", point_groups)
        out.note("importance", "c_j = sum over point-based groups of the renormalised weight of point j's bin/codeword, divided by max_j c_j")
        out.note("rendering", "points projected with the features artifact's intrinsics, z-buffered disc splats over the dimmed colour image, cropped")

    config = {"project": settings, "seed": cfg.seed}
    inputs = {"train": train, "features": features, "segment": segment, "ingest": ingest}
    return artifacts.produce(cfg, "project", config=config,
                             inputs=inputs if predict is None else {"predict": predict, **inputs}, build=build)


def predicted_from(outputs_root, predict: artifacts.Artifact, name: str) -> artifacts.Artifact:
    """The artifact a predict artifact names as its input ``name`` (``train``: the model;
    ``features``: the new captures' features)."""
    ref = (predict.manifest.get("inputs") or {}).get(name)
    if not ref:
        raise AffordlearnError(f"{predict.path / artifacts.MANIFEST}: predict artifact {predict.key} has no {name} input")
    return artifacts.load_reference(outputs_root, ref)


main = hydra_stage("project", run)
