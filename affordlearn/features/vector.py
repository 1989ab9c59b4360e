"""The paper's named feature vector: the group table, per-capture descriptors, assembly.

Featurising captures takes two passes because the bag-of-words codebooks are fitted on the
descriptors of all captures (without labels):

1. :func:`describe_capture` computes everything that needs only the capture: the global shape
   groups, the pixel histograms (and each point's bin), FPFH per voxel at every radius, the HoG
   block descriptors and the image crop the material classifier and the CNN look at.
2. :func:`fit_codebooks` fits the FPFH and HoG codebooks on the pooled descriptors (or they are
   loaded from an earlier features artifact), and :func:`assemble_vector` turns one description
   plus its material scores into the vector and the per-point codes.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Mapping, Sequence

import cv2
import numpy as np

from affordlearn.errors import AffordlearnError
from affordlearn.features.codebook import assign_words, bow_histogram, fit_codebook
from affordlearn.features.crop import object_crop
from affordlearn.features.fpfh import fpfh_on_grid
from affordlearn.features.groups import FeatureGroup
from affordlearn.features.hog import hog_cell_descriptors
from affordlearn.features.image import PIXEL_GROUPS, color_stats, pixel_histogram_groups
from affordlearn.geometry.primitives import primitive_scores
from affordlearn.geometry.shape import convex_hull_volume, principal_elongation, table_aligned_box
from affordlearn.geometry.voxel import estimate_normals, voxel_downsample


#: Settings measured and retired (docs/EXPERIMENTS.md) with the value today's code computes. A
#: config that still holds another value (an artifact made before they went, whose settings
#: predict and transfer copy) would be featurised differently without a word: it is refused.
RETIRED = {"crop_background": "keep", "crop_shape": "box"}


@dataclass(frozen=True)
class FeatureParams:
    """Settings of the features (``features`` config group), as plain values."""

    fpfh_names: tuple[str, ...] = ("fpfh_r5cm", "fpfh_r2cm", "fpfh_r6cm")
    fpfh_radii_m: tuple[float, ...] = (0.05, 0.02, 0.06)
    fpfh_words: tuple[int, ...] = (40, 20, 40)
    fpfh_voxel_fraction: float = 0.2
    fpfh_max_voxels: int = 3000
    hog_words: int = 40
    hog_patch_px: int = 96
    crop_pad: float = 0.1
    primitive_voxel_m: float = 0.004
    primitive_tolerance_m: float = 0.005
    primitive_max_angle_deg: float = 30.0
    primitive_iterations: int = 256
    primitive_max_points: int = 1000
    codebook_max_descriptors: int = 20000
    min_points: int = 10

    @classmethod
    def from_config(cls, cfg: Mapping) -> "FeatureParams":
        """Build from the ``features`` config group (see ``conf/features/default.yaml``)."""
        for key, kept in RETIRED.items():
            if key in cfg and str(cfg[key]) != kept:
                raise AffordlearnError(f"features.{key}={cfg[key]}: retired (measured and not kept, docs/EXPERIMENTS.md; "
                                       f"the code is at git tag experiments-2026-12); today's features use {kept}")
        fpfh, prim, hog = cfg["fpfh"], cfg["primitives"], cfg["hog"]
        return cls(
            fpfh_names=tuple(str(n) for n in fpfh["names"]),
            fpfh_radii_m=tuple(float(r) for r in fpfh["radii_m"]),
            fpfh_words=tuple(int(w) for w in fpfh["words"]),
            fpfh_voxel_fraction=float(fpfh["voxel_fraction"]),
            fpfh_max_voxels=int(fpfh["max_voxels"]),
            hog_words=int(hog["words"]),
            hog_patch_px=int(hog["patch_px"]),
            crop_pad=float(cfg["crop_pad"]),
            primitive_voxel_m=float(prim["voxel_m"]),
            primitive_tolerance_m=float(prim["tolerance_m"]),
            primitive_max_angle_deg=float(prim["max_angle_deg"]),
            primitive_iterations=int(prim["iterations"]),
            primitive_max_points=int(prim["max_points"]),
            codebook_max_descriptors=int(cfg["codebook"]["max_descriptors"]),
            min_points=int(cfg["min_points"]),
        )

    def __post_init__(self):
        if not (len(self.fpfh_names) == len(self.fpfh_radii_m) == len(self.fpfh_words)):
            raise ValueError("features.fpfh: names, radii_m and words must have the same length")


def group_table(params: FeatureParams, n_materials: int) -> list[FeatureGroup]:
    """The groups of SPEC section 4, in order (234 columns with the paper's settings)."""
    widths: list[tuple[str, int, bool]] = [
        ("volume", 1, False),
        ("shape_primitive", 3, False),
        ("elongation", 2, False),
        ("dimensions", 3, False),
        ("intensity_grad1", 11, True),
        ("intensity_grad2", 11, True),
        ("intensity_grad3", 11, True),
        ("brightness", 11, True),
        ("color_quantization", 32, True),
        ("color_stats", 3, False),
    ]
    widths += [(name, words, True) for name, words in zip(params.fpfh_names, params.fpfh_words)]
    widths += [("hog", params.hog_words, False), ("material", n_materials, False)]
    groups, start = [], 0
    for name, width, point_based in widths:
        groups.append(FeatureGroup(name, start, start + width, point_based))
        start += width
    return groups


def column_names(groups: Sequence[FeatureGroup]) -> list[str]:
    """``group[i]`` for every column."""
    return [f"{g.name}[{i}]" for g in groups for i in range(g.width)]


def point_group_names(params: FeatureParams) -> list[str]:
    """Groups whose bin or codeword every point keeps (in ``codes/<capture>.npz``)."""
    return list(PIXEL_GROUPS) + list(params.fpfh_names)


@dataclass
class CaptureDescription:
    """What pass 1 computes for one capture (see the module docstring)."""

    n_points: int
    geometric: dict[str, np.ndarray]
    histograms: dict[str, np.ndarray]
    point_codes: dict[str, np.ndarray]
    color_stats: np.ndarray
    fpfh: dict[str, tuple[np.ndarray, np.ndarray]]
    hog: np.ndarray
    crop: np.ndarray
    seconds: dict[str, float] = field(default_factory=dict)


def _check_cloud(xyz: np.ndarray, pixel: np.ndarray, plane: np.ndarray, mask: np.ndarray, min_points: int) -> None:
    if xyz.ndim != 2 or xyz.shape[1] != 3 or len(xyz) != len(pixel):
        raise ValueError(f"object cloud has shape {xyz.shape} with {len(pixel)} pixels")
    if len(xyz) < min_points:
        raise ValueError(f"object has only {len(xyz)} point(s), need at least {min_points}")
    if not np.isfinite(xyz).all():
        raise ValueError("object cloud has NaN or infinite coordinates")
    if plane.shape != (4,) or not np.isfinite(plane).all() or abs(np.linalg.norm(plane[:3]) - 1) > 1e-3:
        raise ValueError(f"table plane {plane} is not a finite plane with a unit normal")
    h, w = mask.shape
    if pixel.min() < 0 or pixel[:, 0].max() >= h or pixel[:, 1].max() >= w:
        raise ValueError(f"point pixels fall outside the {h} x {w} mask")


def describe_capture(
    xyz: np.ndarray,
    pixel: np.ndarray,
    plane: np.ndarray,
    rgb: np.ndarray,
    mask: np.ndarray,
    params: FeatureParams,
    seed: int = 0,
) -> CaptureDescription:
    """Pass 1 for one capture.

    Parameters
    ----------
    xyz : ndarray (n, 3)
        Object points, camera frame (metres).
    pixel : ndarray (n, 2)
        ``(row, col)`` of each point in the depth image (= mask) grid.
    plane : ndarray (4,)
        Table plane, unit normal towards the camera.
    rgb : ndarray (H', W', 3) uint8
        Colour image; resized to the mask's size when they differ.
    mask : ndarray (H, W)
        Object mask (nonzero = object).
    params : FeatureParams
    seed : int
        Seeds the primitive fits (same input and seed, same features).

    Raises
    ------
    ValueError
        One-line reason when the capture cannot be featurised (too few points, NaN, ...).
    """
    xyz = np.asarray(xyz, dtype=np.float64)
    pixel = np.asarray(pixel, dtype=np.int64)
    plane = np.asarray(plane, dtype=np.float64)
    mask = np.asarray(mask) > 0
    _check_cloud(xyz, pixel, plane, mask, params.min_points)
    if rgb.shape[:2] != mask.shape:
        rgb = cv2.resize(rgb, (mask.shape[1], mask.shape[0]), interpolation=cv2.INTER_AREA)
    seconds: dict[str, float] = {}
    geometric: dict[str, np.ndarray] = {}

    t = time.perf_counter()
    geometric["volume"] = np.array([convex_hull_volume(xyz, plane)])
    seconds["volume"] = time.perf_counter() - t
    t = time.perf_counter()
    centres, _ = voxel_downsample(xyz, params.primitive_voxel_m)
    normals = estimate_normals(centres, 2.0 * params.primitive_voxel_m, max_nn=30)
    geometric["shape_primitive"] = primitive_scores(
        centres, normals, plane, params.primitive_tolerance_m, params.primitive_max_angle_deg,
        params.primitive_iterations, params.primitive_max_points, seed,
    )
    seconds["shape_primitive"] = time.perf_counter() - t
    t = time.perf_counter()
    geometric["elongation"] = principal_elongation(xyz)
    seconds["elongation"] = time.perf_counter() - t
    t = time.perf_counter()
    geometric["dimensions"] = table_aligned_box(xyz, plane)[0]
    seconds["dimensions"] = time.perf_counter() - t

    t = time.perf_counter()
    pixel_groups = pixel_histogram_groups(rgb, mask)
    histograms = {name: hist for name, (hist, _) in pixel_groups.items()}
    point_codes = {name: codes[pixel[:, 0], pixel[:, 1]].astype(np.int16) for name, (_, codes) in pixel_groups.items()}
    colour_codes = pixel_groups["color_quantization"][1]
    stats = color_stats(colour_codes[colour_codes >= 0])
    seconds["pixel_histograms"] = time.perf_counter() - t

    fpfh = {}
    for name, radius in zip(params.fpfh_names, params.fpfh_radii_m):
        t = time.perf_counter()
        grid = fpfh_on_grid(xyz, radius, params.fpfh_voxel_fraction, max_voxels=params.fpfh_max_voxels)
        fpfh[name] = (grid.descriptors, grid.point_voxel)
        seconds[name] = time.perf_counter() - t
    t = time.perf_counter()
    hog = hog_cell_descriptors(rgb, mask, patch_size=params.hog_patch_px, pad=params.crop_pad)
    seconds["hog"] = time.perf_counter() - t
    crop = object_crop(rgb, mask, pad=params.crop_pad)
    return CaptureDescription(len(xyz), geometric, histograms, point_codes, stats, fpfh, hog, crop, seconds)


def fit_codebooks(
    descriptions: Sequence[CaptureDescription], params: FeatureParams, seed: int
) -> dict[str, np.ndarray]:
    """k-means codebooks (name -> centres) for every FPFH radius and for HoG, without labels."""
    books = {}
    for k, (name, words) in enumerate(zip(params.fpfh_names, params.fpfh_words)):
        pool = np.concatenate([d.fpfh[name][0] for d in descriptions], axis=0)
        books[name] = fit_codebook(pool, words, seed + k, params.codebook_max_descriptors)
    pool = np.concatenate([d.hog for d in descriptions], axis=0)
    books["hog"] = fit_codebook(pool, params.hog_words, seed + len(params.fpfh_names), params.codebook_max_descriptors)
    return books


def check_codebooks(books: Mapping[str, np.ndarray], params: FeatureParams) -> None:
    """Raise ValueError when loaded codebooks do not match the configured groups."""
    expected = dict(zip(params.fpfh_names, params.fpfh_words))
    expected["hog"] = params.hog_words
    for name, words in expected.items():
        if name not in books:
            raise ValueError(f"codebook '{name}' is missing")
        if books[name].shape[0] != words:
            raise ValueError(f"codebook '{name}' has {books[name].shape[0]} words, config says {words}")


def assemble_vector(
    desc: CaptureDescription,
    codebooks: Mapping[str, np.ndarray],
    material_scores: np.ndarray,
    groups: Sequence[FeatureGroup],
    params: FeatureParams,
) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Pass 2 for one capture: the feature vector and every point's bin or codeword.

    Returns
    -------
    x : ndarray (D,) float64
        Finite; columns as in ``groups``.
    codes : dict of name -> ndarray (n,) int16
        For every point-based group, -1 where undefined.
    """
    parts: dict[str, np.ndarray] = dict(desc.geometric)
    parts.update(desc.histograms)
    parts["color_stats"] = desc.color_stats
    codes = dict(desc.point_codes)
    for name, words in zip(params.fpfh_names, params.fpfh_words):
        descriptors, point_voxel = desc.fpfh[name]
        voxel_words = assign_words(descriptors, codebooks[name])
        parts[name] = bow_histogram(voxel_words, words)
        codes[name] = voxel_words[point_voxel].astype(np.int16) if len(voxel_words) else np.full(desc.n_points, -1, np.int16)
    parts["hog"] = bow_histogram(assign_words(desc.hog, codebooks["hog"]), params.hog_words)
    parts["material"] = np.asarray(material_scores, dtype=np.float64).ravel()
    x = np.zeros(groups[-1].stop)
    for g in groups:
        value = np.asarray(parts[g.name], dtype=np.float64).ravel()
        if value.shape != (g.width,):
            raise ValueError(f"group {g.name} has {value.size} values, expected {g.width}")
        x[g.start : g.stop] = value
    # Degenerate clouds (a flat object: zero-volume hull) give zeros, never NaN.
    x[~np.isfinite(x)] = 0.0
    return x, codes
