"""segment-plane for one capture: table surface, points above it, the object, its mask.

Real captures need two allowances beyond "points 1-50 cm above the plane" (SPEC section 4):

* A cloth over a box is not flat: it domes by about a centimetre. The heights are measured
  against a quadratic surface fitted to the plane's inliers (``table_surface="quadratic"``),
  not against the plane itself; the plane is still what the features use.
* Flat tools lying on the table (knives, scissors, saws) rise only millimetres above it, and
  their metal often returns no depth at all. So the object grows from its seed (points at least
  ``min_height_m`` high) into connected points at least ``grow_height_m`` high, and into holes of
  missing depth that the table surrounds (``fill_dropout``) and into pixels whose colour
  stands out from the table's (``colour_contrast``, when the colour image is given; some flat
  tools show no depth signal at all). Those pixels get the point where their ray meets the
  table surface, flagged ``filled``: a flat object lies on the table, so that is where it is.
* Glass returns little depth: thick dropout holes touching the object join its mask (not its
  cloud), and so does whatever the mask encloses (a bowl's floor, a mug's inside). The mask is
  therefore a superset of the points' pixels.

What is an object is a question of the table, not of one rig: a candidate must rest on the table
(its lowest points within the depth noise of it) and stand over it (the table reaches beyond its
base, seen from the camera). A wall or a board rising behind the table's far edge, furniture beyond
it, and a gripper or a hand held above it fail one or the other (:func:`candidate_verdict`); the
reasons are kept (``ObjectSegment.rejected``), and so is why the object was chosen among the rest.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import cv2
import numpy as np

from affordlearn.geometry.backproject import valid_depth_m
from affordlearn.geometry.cluster import object_inliers, voxel_clusters
from affordlearn.geometry.plane import fit_table_plane, height_above_plane, table_frame


class SegmentationError(ValueError):
    """The capture holds no usable object (the message is the one-line reason)."""


@dataclass(frozen=True)
class ObjectSegment:
    """The object of one capture.

    Attributes
    ----------
    xyz : ndarray (n, 3) float32
        Object points in the camera frame (metres).
    pixel : ndarray (n, 2) int32
        ``(row, col)`` of each point in the depth image.
    filled : ndarray (n,) bool
        Points placed on the table surface in a depth dropout hole (no reading there).
    plane : ndarray (4,) float64
        Table plane, unit normal towards the camera.
    mask : ndarray (H, W) uint8
        255 on the object's pixels (depth image size).
    n_table_points : int
        Inliers of the table plane (for diagnostics).
    chosen : str
        Why this candidate was chosen among those on the table.
    rejected : tuple of str
        Why each rejected candidate is not an object on the table.
    """

    xyz: np.ndarray
    pixel: np.ndarray
    filled: np.ndarray
    plane: np.ndarray
    mask: np.ndarray
    n_table_points: int
    chosen: str = ""
    rejected: tuple = ()


def _disk(size: int) -> np.ndarray:
    return cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (size, size))


def close_mask(mask: np.ndarray, close_px: int) -> np.ndarray:
    """Morphological closing with an elliptic kernel (fills pinholes of depth dropout)."""
    if close_px <= 1:
        return mask
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (close_px, close_px))
    return cv2.morphologyEx(mask, cv2.MORPH_CLOSE, kernel)


def fit_surface_offset(
    xyz: np.ndarray, plane: np.ndarray, inliers: np.ndarray, degree: int = 2, max_points: int = 10000
) -> np.ndarray:
    """Coefficients of a polynomial height field h(u, v) over the table frame, on the inliers.

    Returns coefficients for :func:`surface_offset`; degree 0 gives the plane itself.
    """
    if degree == 0 or inliers.sum() < 20:
        return np.zeros(1)
    index = np.nonzero(inliers)[0]
    index = index[:: max(1, len(index) // max_points)]  # a regular subsample is plenty for 6 coefficients
    uvh = (xyz[index].astype(np.float64)) @ table_frame(plane).T
    design = _poly_design(uvh[:, 0], uvh[:, 1], degree)
    h = uvh[:, 2] + plane[3]
    coef, *_ = np.linalg.lstsq(design, h, rcond=None)
    # One reweighting step: drop the worst 10 % (object feet, cloth folds) and refit.
    resid = np.abs(design @ coef - h)
    keep = resid <= np.quantile(resid, 0.9)
    coef, *_ = np.linalg.lstsq(design[keep], h[keep], rcond=None)
    return coef


def _poly_design(u: np.ndarray, v: np.ndarray, degree: int) -> np.ndarray:
    out = np.empty((len(u), (degree + 1) * (degree + 2) // 2), dtype=u.dtype)
    k = 0
    for i in range(degree + 1):
        for j in range(degree + 1 - i):
            out[:, k] = u**i * v**j
            k += 1
    return out


def surface_offset(xyz: np.ndarray, plane: np.ndarray, coef: np.ndarray) -> np.ndarray:
    """Height of the table surface above the plane below each point."""
    if len(coef) == 1:
        return np.full(len(xyz), float(coef[0]))
    degree = int(round((np.sqrt(8 * len(coef) + 1) - 3) / 2))
    xyz = np.asarray(xyz)
    dtype = np.float32 if xyz.dtype == np.float32 else np.float64
    uv = xyz.astype(dtype, copy=False) @ table_frame(plane)[:2].T.astype(dtype)
    return _poly_design(uv[:, 0], uv[:, 1], degree) @ coef.astype(dtype)


def _enclosed_holes(
    missing: np.ndarray, table_like: np.ndarray, min_area: int, ring_px: int, min_table_fraction: float,
    min_radius_px: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Missing-depth holes the image border does not cut, in two kinds.

    Returns
    -------
    flat : ndarray (H, W) bool
        Holes the table surrounds (at least ``min_table_fraction`` of a ``ring_px`` ring):
        a flat object whose surface returned no depth (metal, black plastic).
    inside : ndarray (H, W) bool
        Other holes at least ``2 * min_radius_px`` thick: dropout on the object itself
        (glass). Thin holes beside tall objects are the projector's shadow and are neither.
    """
    n, labels, stats, _ = cv2.connectedComponentsWithStats(missing.astype(np.uint8), connectivity=8)
    h, w = missing.shape
    kind = np.zeros(n, dtype=np.int8)  # 0 none, 1 flat, 2 inside
    kernel = np.ones((2 * ring_px + 1, 2 * ring_px + 1), np.uint8)
    for k in range(1, n):
        x, y, bw, bh, area = stats[k]
        if area < min_area or x == 0 or y == 0 or x + bw >= w or y + bh >= h:
            continue  # too small, or touches the border (background beyond the table)
        y0, y1 = max(0, y - ring_px), min(h, y + bh + ring_px)
        x0, x1 = max(0, x - ring_px), min(w, x + bw + ring_px)
        blob = (labels[y0:y1, x0:x1] == k).astype(np.uint8)
        ring = (cv2.dilate(blob, kernel) > 0) & (blob == 0) & ~missing[y0:y1, x0:x1]
        if ring.sum() == 0:
            continue
        if table_like[y0:y1, x0:x1][ring].mean() >= min_table_fraction:
            kind[k] = 1
        elif cv2.distanceTransform(np.pad(blob, 1), cv2.DIST_L2, 3).max() >= min_radius_px:
            kind[k] = 2
    kind[0] = 0
    pixel_kind = kind[labels]
    return pixel_kind == 1, pixel_kind == 2


def projector_shadow(z: np.ndarray, focal_px: float, baseline_m: float, min_step_m: float = 0.02) -> np.ndarray:
    """Missing pixels explained as the structured-light projector's shadow of a nearer edge.

    Along a row, a run of missing pixels between a near surface (the occluder) and a far one
    (the table behind it) is a shadow when it is no longer than the disparity step between
    them, ``focal * baseline * (1/near - 1/far)`` pixels (plus a little slack).
    """
    h, w = z.shape
    valid = np.isfinite(z)
    cols = np.broadcast_to(np.arange(w), (h, w))
    left = np.maximum.accumulate(np.where(valid, cols, -1), axis=1)
    right = np.minimum.accumulate(np.where(valid, cols, w)[:, ::-1], axis=1)[:, ::-1]
    rows = np.broadcast_to(np.arange(h)[:, None], (h, w))
    inner = ~valid & (left >= 0) & (right < w)
    zl = np.where(inner, z[rows, np.clip(left, 0, w - 1)], np.nan)
    zr = np.where(inner, z[rows, np.clip(right, 0, w - 1)], np.nan)
    near, far = np.fmin(zl, zr), np.fmax(zl, zr)
    with np.errstate(invalid="ignore", divide="ignore"):
        expected = focal_px * baseline_m * (1.0 / near - 1.0 / far)
        run = right - left - 1
        return inner & (far - near > min_step_m) & (run <= 1.5 * expected + 3)


def fill_enclosed(mask: np.ndarray) -> np.ndarray:
    """The mask with every region it encloses filled (a bowl's floor, a mug's inside)."""
    padded = np.pad((mask > 0).astype(np.uint8), 1)
    outside = padded.copy()
    flood = np.zeros((padded.shape[0] + 2, padded.shape[1] + 2), np.uint8)
    cv2.floodFill(outside, flood, (0, 0), 1)
    enclosed = outside[1:-1, 1:-1] == 0
    return np.where(enclosed | (mask > 0), 255, 0).astype(np.uint8)


def table_colour_distance(
    lab: np.ndarray, table_pixels: np.ndarray, trim: float = 0.9, where: np.ndarray | None = None
) -> np.ndarray:
    """Mahalanobis distance (in table standard deviations) of every pixel's CIELab colour to the table's.

    With ``where`` (H x W bool), only those pixels are computed; the others are 0.

    The table's colour is a Gaussian fitted to the table pixels with the least typical
    ``1 - trim`` of them trimmed twice (objects lying flat are among the plane's inliers).
    """
    colours = lab[table_pixels[:, 0], table_pixels[:, 1]].astype(np.float64)
    colours = colours[:: max(1, len(colours) // 5000)]  # a regular subsample fixes 9 numbers well
    mean = np.median(colours, axis=0)
    cov = np.cov((colours - mean).T) + 1e-6 * np.eye(3)
    for _ in range(2):
        d2 = np.einsum("ij,jk,ik->i", colours - mean, np.linalg.inv(cov), colours - mean)
        keep = d2 <= np.quantile(d2, trim)
        mean = colours[keep].mean(axis=0)
        cov = np.cov(colours[keep].T) + 1.0 * np.eye(3)  # +1: JPEG quantisation floor
    # Whiten with the Cholesky factor of the precision: d^2 = ||(c - mean) W||^2.
    whiten = np.linalg.cholesky(np.linalg.inv(cov)).astype(np.float32)
    if where is None:
        where = np.ones(lab.shape[:2], dtype=bool)
    diff = lab[where].astype(np.float32) - mean.astype(np.float32)
    out = np.zeros(lab.shape[:2], dtype=np.float32)
    out[where] = np.sqrt(np.einsum("ij,ij->i", diff @ whiten, diff @ whiten))
    return out


def rays_to_surface(
    rows: np.ndarray, cols: np.ndarray, intrinsics: Mapping[str, float], plane: np.ndarray, coef: np.ndarray
) -> np.ndarray:
    """Points where the pixels' rays meet the table surface (plane + polynomial offset)."""
    k = intrinsics
    ray = np.stack([(cols - k["cx"]) / k["fx"], (rows - k["cy"]) / k["fy"], np.ones(len(rows))], axis=1)
    denom = ray @ plane[:3]
    t = -plane[3] / denom
    for _ in range(2):  # fixed point: the offset varies slowly over the table
        offset = surface_offset(ray * t[:, None], plane, coef)
        t = -(plane[3] - offset) / denom
    return ray * t[:, None]


#: Bearing bins (round the camera's foot on the table plane) of :func:`table_reach`: half a degree.
REACH_BINS = 720


def _bearing_bins(uv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Bearing bin and distance of table-frame points from the camera's foot (the frame's origin)."""
    theta = np.arctan2(uv[:, 1], uv[:, 0])
    bins = ((theta + np.pi) / (2 * np.pi) * REACH_BINS).astype(np.int64) % REACH_BINS
    return bins, np.hypot(uv[:, 0], uv[:, 1])


def table_reach(table_uv: np.ndarray) -> np.ndarray:
    """How far the table reaches from the camera's foot on its plane, per bearing bin (metres; -inf
    where no table point lies). ``table_uv``: the table's points in :func:`table_frame` coordinates,
    whose origin is the camera's foot. A bin the table's sampling missed takes its neighbours' reach."""
    bins, r = _bearing_bins(table_uv)
    reach = np.full(REACH_BINS, -np.inf)
    np.maximum.at(reach, bins, r)
    return np.maximum(reach, np.maximum(np.roll(reach, 1), np.roll(reach, -1)))


def feet_seen(xyz: np.ndarray, height: np.ndarray, plane: np.ndarray, z: np.ndarray,
              intrinsics: Mapping[str, float], tolerance: float = 0.02) -> float:
    """Share of the points whose foot (the table straight under them) the camera sees: the depth at
    the foot's pixel within ``tolerance`` (relative) of the foot's. High under a thing held above
    the table seen from the side; a resting object hides most of its own footprint (a ball or a
    lying bottle only the part its upper half overhangs, about half)."""
    if len(xyz) == 0:
        return 0.0
    k = intrinsics
    xyz = xyz[:: max(1, len(xyz) // 2000)].astype(np.float64)  # a regular subsample: a share needs no more
    height = height[:: max(1, len(height) // 2000)][: len(xyz)].astype(np.float64)
    feet = xyz - height[:, None] * np.asarray(plane[:3], np.float64)
    zf = feet[:, 2]
    with np.errstate(invalid="ignore", divide="ignore"):
        col = np.rint(k["fx"] * feet[:, 0] / zf + k["cx"])
        row = np.rint(k["fy"] * feet[:, 1] / zf + k["cy"])
    inside = (zf > 0) & (col >= 0) & (col < z.shape[1]) & (row >= 0) & (row < z.shape[0])
    r, c = row[inside].astype(np.int64), col[inside].astype(np.int64)
    with np.errstate(invalid="ignore"):
        seen = np.abs(z[r, c] - zf[inside]) <= tolerance * zf[inside]
    return float(seen.sum()) / len(xyz)


def candidate_verdict(
    height: np.ndarray,
    uv: np.ndarray,
    z: np.ndarray,
    reach: np.ndarray,
    feet_share: float = 1.0,
    *,
    quantile: float = 0.01,
    max_gap_m: float = 0.03,
    base_band_m: float = 0.02,
    beyond_margin_m: float = 0.03,
    min_over_share: float = 0.5,
    min_feet_seen: float = 0.9,
    min_wall_m: float = 0.5,
) -> str | None:
    """Why a candidate (its measured points: ``height`` above the table surface, ``uv`` in the table
    frame, camera depth ``z``) is not an object on the table, or None when it is one.

    It is held above the table when its lowest points (the ``quantile`` of its heights: a few
    flying pixels do not count) are more than ``max_gap_m`` above the surface (a gap that grows as
    the depth noise does, with the square of the distance beyond 1 m) and the table under at least
    ``min_feet_seen`` of its points is in view (``feet_share``, :func:`feet_seen`): a ball or a
    lying bottle shows only its upper half, but hides the table under part of itself. Looking
    straight down, a held thing hides the table under it too, and only the other tests and the
    choice can leave it out. Its base (the points within
    ``base_band_m`` of its lowest) stands over the table when, for at least ``min_over_share`` of
    them, the table ``reach`` at their bearing lies at least ``beyond_margin_m`` farther from the
    camera: the table goes on behind an object on it, not behind a wall at its far edge, and not
    beside furniture off its side. A candidate narrower than ``min_wall_m`` (its widest extent on
    the table plane) is not rejected so: a mug at the far edge of a small support hides the table
    behind itself just as a wall's base does, but a wall or a board spans more than an object.
    """
    if len(height) == 0:
        return None  # flat evidence only (dropout holes, colour): found on the table itself
    low = float(np.quantile(height, quantile))
    z_low = float(np.median(z[height <= low + base_band_m]))
    gap = max_gap_m * max(1.0, z_low**2)
    if low > gap and feet_share >= min_feet_seen:
        return f"held {100 * low:.0f} cm above the table, which is seen under it (a gripper, a hand)"
    base = height <= low + base_band_m
    bins, r = _bearing_bins(uv[base])
    over = float(np.mean(r + beyond_margin_m <= reach[bins]))
    if over < min_over_share and float(np.ptp(uv, axis=0).max()) >= min_wall_m:
        return f"beyond the table's edge (the table reaches past {100 * over:.0f} % of its base: a wall, furniture)"
    return None


def segment_object(
    depth: np.ndarray,
    intrinsics: Mapping[str, float],
    *,
    depth_max_m: float | None = None,
    depth_min_m: float = 0.0,
    plane_distance_m: float = 0.01,
    plane_iterations: int = 200,
    plane_max_points: int = 6000,
    min_facing_cos: float = 0.3,
    plane_max_down: float | None = None,
    table_surface: str = "quadratic",
    min_height_m: float = 0.01,
    max_height_m: float = 0.50,
    grow_height_m: float = 0.004,
    voxel_m: float = 0.01,
    min_cluster_points: int = 50,
    fill_dropout: bool = True,
    min_hole_px: int = 150,
    hole_ring_px: int = 3,
    hole_min_table_fraction: float = 0.75,
    hole_min_radius_px: float = 6.0,
    shadow_baseline_m: float = 0.075,
    min_relative_area: float = 0.25,
    mask_close_px: int = 5,
    rgb: np.ndarray | None = None,
    colour_contrast: bool = True,
    colour_sigma: float = 10.0,
    table_erode_px: int = 10,
    registration_px: int = 10,
    outlier_voxel_m: float = 0.01,
    outlier_min_neighbours: int = 8,
    outlier_gap_m: float = 0.02,
    outlier_min_cluster_share: float = 0.02,
    rest: Mapping[str, float] | None = None,
    seed: int = 0,
    support: tuple[np.ndarray, np.ndarray] | None = None,
) -> ObjectSegment:
    """Segment the object lying or standing on the table in one depth image.

    Back-project, RANSAC the table plane facing the camera, measure heights above the table
    surface, seed objects with voxel clusters of points ``min_height_m``-``max_height_m`` high
    (and, with ``fill_dropout``, with dropout holes the table surrounds), grow each seed in the
    image into touching points at least ``grow_height_m`` high, reject those that do not rest on
    the table and stand over it (:func:`candidate_verdict` with the ``rest`` arguments), and keep,
    among the large ones left, the one whose pixel centroid is nearest the image centre. Its points then lose the isolated ones and small
    detached clusters (:func:`~affordlearn.geometry.cluster.object_inliers` with the
    ``outlier_*`` arguments): growing in the image joins the flying pixels at every depth edge,
    which lie in 3-D far behind the object.

    With ``support=(plane, pixels)`` the plane is given instead of fitted (its inliers only among
    ``pixels``, H x W bool): :func:`segment_on_support` segments again on the top of a support.

    Raises
    ------
    SegmentationError
        With a one-line reason when there is no depth, no plane or no object.
    """
    k = intrinsics
    zmax = float(k["depth_max_m"] if depth_max_m is None else depth_max_m)
    z = valid_depth_m(depth, float(k["depth_scale"]), zmax, depth_min_m)
    valid = np.isfinite(z)
    n_valid = int(valid.sum())
    if n_valid == 0:
        raise SegmentationError("depth image has no valid reading (all 0 or outside depth_min_m-depth_max_m)")
    if n_valid < 100:
        raise SegmentationError(f"only {n_valid} valid depth readings, too few for a table plane")
    rows, cols = np.nonzero(valid)
    zz = z[rows, cols]
    xyz = np.empty((len(rows), 3), dtype=np.float32)
    xyz[:, 0] = (cols - np.float32(k["cx"])) * (zz / np.float32(k["fx"]))
    xyz[:, 1] = (rows - np.float32(k["cy"])) * (zz / np.float32(k["fy"]))
    xyz[:, 2] = zz
    if support is not None:  # a given support plane; its inliers only within the given pixels
        plane, where = support
        inliers = (np.abs(height_above_plane(xyz, plane)) < plane_distance_m) & where[rows, cols]
    else:
        try:
            plane, inliers = fit_table_plane(
                xyz, plane_distance_m, plane_iterations, seed, plane_max_points, min_facing_cos, plane_max_down
            )
        except ValueError as err:
            raise SegmentationError(f"no table plane: {err}") from None
    degree = {"plane": 0, "quadratic": 2}[table_surface]
    coef = fit_surface_offset(xyz, plane, inliers, degree)
    height = height_above_plane(xyz, plane) - surface_offset(xyz, plane, coef)

    shape = depth.shape
    height_img = np.full(shape, np.nan)
    height_img[rows, cols] = height
    strong = (height >= min_height_m) & (height <= max_height_m)
    weak_img = (height_img >= grow_height_m) & (height_img <= max_height_m)
    if support is not None:  # on a support's top: the object is among the given pixels (not the room beyond)
        strong &= where[rows, cols]
        weak_img &= where
    # Speckle of the cloth at the low threshold must not bridge objects: open it first.
    weak_img = cv2.morphologyEx(weak_img.astype(np.uint8), cv2.MORPH_OPEN, np.ones((3, 3), np.uint8)) > 0

    seeds = np.zeros(shape, dtype=bool)
    labels = voxel_clusters(xyz[strong], voxel_m, min_cluster_points)
    seed_pix = np.stack([rows[strong], cols[strong]], axis=1)[labels >= 0]
    seeds[seed_pix[:, 0], seed_pix[:, 1]] = True
    table_like = np.abs(height_img) < min_height_m
    flat = np.zeros(shape, dtype=bool)  # evidence of a flat object: no usable height there
    inside = np.zeros(shape, dtype=bool)  # dropout on the object itself: mask, but no points
    if fill_dropout:
        missing = ~valid
        if shadow_baseline_m > 0:
            missing &= ~projector_shadow(z, float(k["fx"]), shadow_baseline_m)
        flat_holes, inside = _enclosed_holes(
            missing, table_like, min_hole_px, hole_ring_px, hole_min_table_fraction, hole_min_radius_px
        )
        flat |= flat_holes
    if colour_contrast and rgb is not None:
        if rgb.shape[:2] != shape:
            rgb = cv2.resize(rgb, (shape[1], shape[0]), interpolation=cv2.INTER_AREA)
        lab = cv2.cvtColor(rgb, cv2.COLOR_RGB2LAB)
        table_pix = np.stack([rows[inliers], cols[inliers]], axis=1)
        # Only on the table itself (its inliers, dropout closed), away from its edges, and not
        # within the colour-depth misregistration of tall objects (their colour would spill).
        footprint = np.zeros(shape, dtype=np.uint8)
        footprint[table_pix[:, 0], table_pix[:, 1]] = 1
        footprint = cv2.morphologyEx(footprint, cv2.MORPH_CLOSE, _disk(2 * table_erode_px + 11))
        n_fp, fp_lab, fp_stats, _ = cv2.connectedComponentsWithStats(footprint, connectivity=8)
        if n_fp > 1:
            footprint = (fp_lab == 1 + int(np.argmax(fp_stats[1:, cv2.CC_STAT_AREA]))).astype(np.uint8)
        if table_erode_px > 0:
            footprint = cv2.erode(footprint, _disk(2 * table_erode_px + 1), borderType=cv2.BORDER_CONSTANT,
                                  borderValue=0)
        tall = np.zeros(shape, dtype=np.uint8)
        tall[rows[strong], cols[strong]] = 1
        if registration_px > 0:
            footprint[cv2.dilate(tall, _disk(2 * registration_px + 1)) > 0] = 0
        # Colour evidence lies on the table (valid and low) or in a dropout hole the image
        # border does not cut (missing depth beyond the table's far edge is background).
        n_miss, miss_lab, miss_stats, _ = cv2.connectedComponentsWithStats((~valid).astype(np.uint8), connectivity=8)
        x, y, bw, bh = (miss_stats[:, i] for i in range(4))
        inner = (x > 0) & (y > 0) & (x + bw < shape[1]) & (y + bh < shape[0])
        inner[0] = False
        low = (valid & (height_img < min_height_m)) | inner[miss_lab]
        where = (footprint > 0) & low
        stands_out = table_colour_distance(lab, table_pix, where=where) > colour_sigma
        flat |= cv2.morphologyEx(stands_out.astype(np.uint8), cv2.MORPH_OPEN, np.ones((3, 3), np.uint8)) > 0
    if flat.any():
        n_flat, flat_lab, flat_stats, _ = cv2.connectedComponentsWithStats(flat.astype(np.uint8), connectivity=8)
        big = flat_stats[:, cv2.CC_STAT_AREA] >= min_hole_px
        big[0] = False
        flat = big[flat_lab]
    candidate = weak_img | seeds | flat | inside
    if not (seeds.any() or flat.any()):
        raise SegmentationError(
            f"no object above the table plane (no cluster of {min_cluster_points} points "
            f"{min_height_m * 100:g}-{max_height_m * 100:g} cm above it)"
        )
    n_comp, comp = cv2.connectedComponents(candidate.astype(np.uint8), connectivity=8)
    seeded = np.zeros(n_comp, dtype=bool)
    seeded[np.unique(comp[seeds | flat])] = True
    seeded[0] = False
    centre = ((shape[0] - 1) / 2.0, (shape[1] - 1) / 2.0)
    counts = np.bincount(comp.ravel(), minlength=n_comp)
    # Only candidates that rest on the table and stand over it are objects on it.
    frame = table_frame(plane)
    uv_all = xyz @ frame[:2].T.astype(np.float32)
    # The table: points on its fitted surface (a cloth domes off the plane by more than its inlier distance).
    on_surface = np.abs(height) < plane_distance_m
    if support is not None:
        on_surface &= where[rows, cols]
    reach = table_reach(uv_all[_table_points(rows, cols, on_surface, shape)])
    point_comp = comp[rows, cols]
    on = seeded[point_comp] & (height <= max_height_m)
    order = np.argsort(point_comp[on], kind="stable")
    index = np.nonzero(on)[0][order]
    starts = np.searchsorted(point_comp[index], np.arange(n_comp + 1))
    rejected = []
    for c in np.nonzero(seeded)[0]:
        if counts[c] < min_cluster_points:  # a speck the opening left: not a candidate
            seeded[c] = False
            continue
        pts = index[starts[c]:starts[c + 1]]
        why = candidate_verdict(height[pts], uv_all[pts], xyz[pts, 2], reach,
                                  feet_seen(xyz[pts], height[pts], plane, z, k), **(rest or {}))
        if why is None:
            continue
        # One image region may hold things apart in 3-D (an object in front of the wall): when
        # it fails as a whole, each part of min_cluster_points or more is judged alone, and the
        # region keeps the parts that pass; a part of a failed region is not spared for being
        # narrow (min_wall_m: the wall's own fragments).
        part = voxel_clusters(xyz[pts], voxel_m, min_cluster_points)
        kept = np.zeros(len(pts), dtype=bool)  # specks between the parts go with the region's failure
        verdicts = [(q, why if part.max() == 0 else
                     candidate_verdict(height[pts[part == q]], uv_all[pts[part == q]], xyz[pts[part == q], 2],
                                       reach, feet_seen(xyz[pts[part == q]], height[pts[part == q]], plane, z, k),
                                       **{**(rest or {}), "min_wall_m": 0.0}))
                    for q in range(int(part.max()) + 1)]
        for q, why_q in verdicts:
            if why_q is None:
                kept |= part == q
            else:
                sel = pts[part == q]
                extent = float(np.ptp(uv_all[sel], axis=0).max())
                rejected.append(f"{len(sel)} points, {100 * extent:.0f} cm across: {why_q}")
        if not kept.any():
            seeded[c] = False
        else:
            comp[rows[pts[~kept]], cols[pts[~kept]]] = 0
    if not seeded.any():
        raise SegmentationError(f"no object on the table ({len(rejected)} candidate(s) rejected: "
                                + "; ".join(rejected) + ")")
    rr, cc = np.nonzero(seeded[comp])
    lab_ = comp[rr, cc]
    size = np.bincount(lab_, minlength=n_comp).astype(np.float64)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean_r = np.bincount(lab_, weights=rr, minlength=n_comp) / size
        mean_c = np.bincount(lab_, weights=cc, minlength=n_comp) / size
    # Nearest the centre among the large candidates left: a stray hole or cloth fold near the
    # centre must not win over the object beside it.
    large = seeded & (size >= min_relative_area * size.max())
    dist = np.where(large, np.hypot(mean_r - centre[0], mean_c - centre[1]), np.inf)
    chosen = int(np.argmin(dist))
    n_large, n_small = int(large.sum()), int(seeded.sum() - large.sum())
    why_chosen = ("the only candidate on the table" if n_large + n_small == 1 else
                  f"nearest the image centre of {n_large} candidate(s) at least {min_relative_area:g} of the "
                  f"largest's area ({n_small} smaller left out)")
    region = comp == chosen

    # Measured points: the region's valid pixels above the growth height; flat evidence
    # without such a height is placed on the table surface.
    measured = region[rows, cols] & (height >= grow_height_m) & (height <= max_height_m)
    measured_img = np.zeros(shape, dtype=bool)
    measured_img[rows[measured], cols[measured]] = True
    fr, fc = np.nonzero(region & flat & ~measured_img)
    on_table = rays_to_surface(fr, fc, k, plane, coef)
    ok = (on_table[:, 2] > 0) & (on_table[:, 2] <= zmax)
    obj_xyz = np.concatenate([xyz[measured], on_table[ok]]).astype(np.float32)
    obj_pix = np.concatenate(
        [np.stack([rows[measured], cols[measured]], axis=1), np.stack([fr[ok], fc[ok]], axis=1)]
    ).astype(np.int32)
    filled = np.concatenate([np.zeros(int(measured.sum()), bool), np.ones(int(ok.sum()), bool)])
    order = np.lexsort((obj_pix[:, 1], obj_pix[:, 0]))  # row-major, like the image
    obj_xyz, obj_pix, filled = obj_xyz[order], obj_pix[order], filled[order]
    if len(obj_xyz) == 0:
        raise SegmentationError("no object above the table plane (the object region has no points)")
    body = object_inliers(obj_xyz, outlier_voxel_m, outlier_min_neighbours, outlier_gap_m, outlier_min_cluster_share)
    obj_xyz, obj_pix, filled = obj_xyz[body], obj_pix[body], filled[body]
    mask = np.zeros(shape, dtype=np.uint8)
    mask[obj_pix[:, 0], obj_pix[:, 1]] = 255
    mask[region & inside] = 255
    mask = fill_enclosed(close_mask(mask, mask_close_px))
    return ObjectSegment(obj_xyz, obj_pix, filled, plane.astype(np.float64), mask, int(inliers.sum()),
                         why_chosen, tuple(rejected))


def _table_points(rows: np.ndarray, cols: np.ndarray, inliers: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """The plane's inliers (bool per point) in its largest 8-connected image region: the table
    itself, not stray points elsewhere in view that happen to lie in its plane."""
    image = np.zeros(shape, np.uint8)
    image[rows[inliers], cols[inliers]] = 1
    n, labels, stats, _ = cv2.connectedComponentsWithStats(image, connectivity=8)
    if n <= 2:
        return inliers
    largest = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    return inliers & (labels[rows, cols] == largest)


def _hull_area_m2(uv: np.ndarray) -> float:
    """Area of the convex hull of 2-d points (metres squared); 0 for fewer than 3."""
    if len(uv) < 3:
        return 0.0
    return float(cv2.contourArea(_convex_hull(uv)))


def _convex_hull(uv: np.ndarray) -> np.ndarray:
    """Corners (h, 2), float32, of the convex hull of 2-d points, in OpenCV's order."""
    return cv2.convexHull(np.ascontiguousarray(uv, dtype=np.float32)).reshape(-1, 2)


def _inward_distance(uv: np.ndarray, hull: np.ndarray) -> np.ndarray:
    """Signed distance (metres) of 2-d points into a convex polygon (its vertices in order, either
    way round): positive inside, the distance to the nearest edge line; negative outside."""
    hull = hull.reshape(-1, 2).astype(np.float64)
    edges = np.roll(hull, -1, axis=0) - hull
    normals = np.stack([-edges[:, 1], edges[:, 0]], axis=1) / np.linalg.norm(edges, axis=1, keepdims=True)
    if (hull.mean(axis=0) - hull[0]) @ normals[0] < 0:  # the vertex centroid is inside: point the normals in
        normals = -normals
    return np.einsum("nkd,kd->nk", uv[:, None, :] - hull[None], normals).min(axis=1)


def _walled_in(
    xyz: np.ndarray,
    top: np.ndarray,
    inliers: np.ndarray,
    *,
    band_m: float = 0.02,
    step_m: float = 0.01,
    n_sectors: int = 8,
    min_walled_sectors: int = 3,
) -> bool:
    """Whether the flat patch ``xyz[inliers]`` is a container's floor, not a support's top.

    Round a support's top the segment falls away (the support's sides, a cloth's drape); round a
    container's floor it rises (the walls and the rim of a pan, a tray, a bowl). Among the
    segment's points within ``band_m`` of the patch's border or beyond it (in the plane's own
    frame), each of ``n_sectors`` angular sectors round the patch votes "wall" when more of its
    points lie ``step_m`` above the patch than below it. A floor has ``min_walled_sectors`` or more
    such sectors and twice as many points above as below. Walls seen from outside show at least
    their far half (three sectors); an object standing at one edge of a support covers a sector
    or two, and the support's near sides, always in view from above, fall below.
    """
    frame = table_frame(top)
    uv = xyz @ frame[:2].T
    hull = _convex_hull(uv[inliers])
    if len(hull) < 3:
        return False
    band = _inward_distance(uv, hull) < band_m
    height = height_above_plane(xyz[band], top)
    centre = uv[inliers].mean(axis=0)
    off = uv[band] - centre
    sector = ((np.arctan2(off[:, 1], off[:, 0]) + np.pi) / (2 * np.pi) * n_sectors).astype(np.int64) % n_sectors
    above = np.bincount(sector[height > step_m], minlength=n_sectors)
    below = np.bincount(sector[height < -step_m], minlength=n_sectors)
    walled = int(((above > below) & (above > 0)).sum())
    return walled >= min_walled_sectors and above.sum() > 2 * below.sum()


def support_top(
    seg: ObjectSegment,
    *,
    min_area_m2: float = 0.03,
    max_tilt_deg: float = 15.0,
    min_fraction: float = 0.3,
    min_height_m: float = 0.01,
    plane_distance_m: float = 0.01,
    plane_iterations: int = 200,
    plane_max_points: int = 6000,
    min_facing_cos: float = 0.3,
    seed: int = 0,
) -> np.ndarray | None:
    """The top of a support the segmented "object" may be (a turntable platform, a box under a
    cloth, a shelf): a plane nearly parallel to ``seg.plane``, at least ``min_height_m`` above
    it, holding at least ``min_fraction`` of the segment's measured points over a convex area of
    at least ``min_area_m2``. None when the segment has no such top.
    """
    xyz = seg.xyz[~seg.filled].astype(np.float64)
    if len(xyz) < 3:
        return None
    frame = table_frame(seg.plane)
    if _hull_area_m2(xyz @ frame[:2].T) < min_area_m2:  # cheap: most objects are smaller than a support
        return None
    try:
        top, inliers = fit_table_plane(xyz, plane_distance_m, plane_iterations, seed + 1, plane_max_points,
                                       min_facing_cos)
    except ValueError:
        return None
    if abs(float(top[:3] @ seg.plane[:3])) < np.cos(np.deg2rad(max_tilt_deg)):
        return None
    if inliers.sum() < min_fraction * len(xyz):
        return None
    if np.median(height_above_plane(xyz[inliers], seg.plane)) < min_height_m:
        return None
    if _hull_area_m2(xyz[inliers] @ frame[:2].T) < min_area_m2:
        return None
    if _walled_in(xyz, top, inliers):  # a pan's or a tray's floor: the container is the object
        return None
    return top


def segment_on_support(
    depth: np.ndarray,
    intrinsics: Mapping[str, float],
    *,
    support_levels: int = 2,
    support_min_area_m2: float = 0.03,
    support_max_tilt_deg: float = 15.0,
    support_min_fraction: float = 0.3,
    **kwargs,
) -> ObjectSegment:
    """:func:`segment_object` against the plane directly under the object, not the largest one.

    Real rigs put the object on a raised support standing on a larger table. Against the table,
    support and object form one segment; when that segment has a flat top
    (:func:`support_top`), the capture is segmented again with the top as the table, and the
    result is kept when an object stands on the top (a cluster of at least
    ``min_cluster_points`` points ``min_height_m`` above it, lying over the support). Up to
    ``support_levels`` supports are climbed (a box on a shelf); 0 is the largest plane alone.
    """
    seg = segment_object(depth, intrinsics, **kwargs)
    min_height = float(kwargs.get("min_height_m", 0.01))
    min_points = int(kwargs.get("min_cluster_points", 50))
    plane_args = {k: kwargs[k] for k in ("plane_distance_m", "plane_iterations", "plane_max_points",
                                         "min_facing_cos", "seed") if k in kwargs}
    for _ in range(int(support_levels)):
        top = support_top(seg, min_area_m2=support_min_area_m2, max_tilt_deg=support_max_tilt_deg,
                          min_fraction=support_min_fraction, min_height_m=min_height, **plane_args)
        if top is None:
            break
        under = cv2.dilate(seg.mask, _disk(7)) > 0
        try:
            above = segment_object(depth, intrinsics, support=(top, under), **kwargs)
        except SegmentationError:
            break  # nothing stands on it: the flat-topped segment is the object (a box, a plate)
        standing = ~above.filled & (height_above_plane(above.xyz, top) >= min_height)
        over = seg.mask[above.pixel[:, 0], above.pixel[:, 1]] > 0
        if standing.sum() < min_points or over.mean() < 0.8:
            break
        seg = above
    return seg


def segment_given_mask(
    depth: np.ndarray,
    intrinsics: Mapping[str, float],
    given: np.ndarray,
    *,
    depth_max_m: float | None = None,
    depth_min_m: float = 0.0,
    plane_distance_m: float = 0.01,
    plane_iterations: int = 200,
    plane_max_points: int = 6000,
    min_facing_cos: float = 0.3,
    plane_max_down: float | None = None,
    max_height_m: float = 0.50,
    ring_px: int = 40,
    min_points: int = 10,
    seed: int = 0,
    **_unused,
) -> ObjectSegment:
    """The object of a mask the data set gives (BOP ``mask_visib``, UMD's labelled pixels).

    The plane the features need is still fitted: on the valid pixels of a ``ring_px`` ring round
    the mask (the surface the object stands on, not the largest plane in view; all pixels outside
    the mask when the ring has too few). The object's points are its mask's valid depth pixels
    no lower than the plane's inlier distance below it and at most ``max_height_m`` above; the
    mask is returned as given.
    """
    k = intrinsics
    given = np.asarray(given, bool)
    if given.shape != depth.shape:
        raise SegmentationError(f"dataset mask is {given.shape[1]}x{given.shape[0]}, depth {depth.shape[1]}x{depth.shape[0]}")
    zmax = float(k["depth_max_m"] if depth_max_m is None else depth_max_m)
    z = valid_depth_m(depth, float(k["depth_scale"]), zmax, depth_min_m)
    valid = np.isfinite(z)
    mask_u8 = given.astype(np.uint8)
    near = cv2.dilate(mask_u8, _disk(2 * ring_px + 1)) > 0
    margin = cv2.dilate(mask_u8, _disk(11)) > 0
    ring = valid & near & ~margin
    if ring.sum() < 100:
        ring = valid & ~margin
    if ring.sum() < 100:
        raise SegmentationError(f"only {int(ring.sum())} valid depth readings outside the dataset mask, too few for a plane")

    def back_project(sel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        r, c = np.nonzero(sel)
        zz = z[r, c]
        pts = np.stack([(c - k["cx"]) * zz / k["fx"], (r - k["cy"]) * zz / k["fy"], zz], axis=1)
        return pts.astype(np.float32), np.stack([r, c], axis=1).astype(np.int32)

    ring_xyz, _ = back_project(ring)
    try:
        plane, inliers = fit_table_plane(ring_xyz, plane_distance_m, plane_iterations, seed, plane_max_points,
                                         min_facing_cos, plane_max_down)
    except ValueError as err:
        raise SegmentationError(f"no table plane round the dataset mask: {err}") from None
    obj_xyz, obj_pix = back_project(given & valid)
    height = height_above_plane(obj_xyz, plane)
    keep = (height >= -plane_distance_m) & (height <= max_height_m)
    obj_xyz, obj_pix = obj_xyz[keep], obj_pix[keep]
    if len(obj_xyz) < min_points:
        raise SegmentationError(f"dataset mask has only {len(obj_xyz)} pixels with depth on or above the table")
    return ObjectSegment(obj_xyz, obj_pix, np.zeros(len(obj_xyz), bool), plane.astype(np.float64),
                         np.where(given, 255, 0).astype(np.uint8), int(inliers.sum()), "the data set's mask")
