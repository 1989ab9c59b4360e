"""Kinect-v1 depth sensor model.

Axial and lateral noise follow Nguyen, Izadi and Lovell, "Modeling Kinect Sensor Noise for
Improved 3D Reconstruction and Tracking" (3DIMPVT 2012):

    sigma_z(z, theta) = 0.0012 + 0.0019 (z - 0.4)^2 + 0.0001 / sqrt(z) * theta^2 / (pi/2 - theta)^2   [m]
    sigma_L(theta)    = 0.8 + 0.035 * theta / (pi/2 - theta)                                        [px]

with z the depth and theta the angle between the surface normal and the camera ray. On top of
that the structured-light principle gives: disparity measured in 1/8 pixel steps (depth steps
grow with z^2), no reading where the projector's pattern cannot reach (grazing surfaces, the
projector's shadow, glass that lets it through, polished metal that mirrors it away) and a
depth image that is slightly misregistered against the colour image.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np


@dataclass(frozen=True)
class KinectParams:
    """Sensor constants (defaults: Kinect v1)."""

    baseline_m: float = 0.075          # IR projector to IR camera
    disparity_focal_px: float = 580.0  # focal length of the IR camera, for disparity
    subpixel: int = 8                  # disparity resolution: 1/8 pixel
    z_min_m: float = 0.4
    z_max_m: float = 4.0
    grazing_start_deg: float = 72.0    # dropout begins ...
    grazing_full_deg: float = 86.0     # ... and is total here
    speckle_dropout: float = 0.0005    # isolated missing pixels anywhere
    blob_scale_px: float = 9.0         # size of glass/metal dropout patches


def axial_sigma(z: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """Axial (depth) noise standard deviation in metres (Nguyen et al. 2012, eq. 2-3)."""
    z = np.asarray(z)
    theta = np.minimum(np.asarray(theta), np.float32(np.deg2rad(89.0)))
    angle = 0.0001 / np.sqrt(np.maximum(z, 1e-3)) * theta**2 / (np.pi / 2 - theta) ** 2
    return 0.0012 + 0.0019 * (z - 0.4) ** 2 + angle


def lateral_sigma_px(theta: np.ndarray) -> np.ndarray:
    """Lateral noise standard deviation in pixels (Nguyen et al. 2012, eq. 4)."""
    theta = np.minimum(np.asarray(theta), np.float32(np.deg2rad(89.0)))
    return 0.8 + 0.035 * theta / (np.float32(np.pi / 2) - theta)


def quantise_disparity(z: np.ndarray, params: KinectParams) -> np.ndarray:
    """Round depth to the nearest depth the sensor's 1/8-pixel disparity steps can express."""
    z = np.asarray(z, float)
    bf = params.baseline_m * params.disparity_focal_px
    with np.errstate(divide="ignore", invalid="ignore"):
        d = np.round(bf / z * params.subpixel) / params.subpixel
        out = bf / d
    return np.where(z > 0, out, 0.0)


def blob_field(shape: tuple[int, int], scale_px: float, rng: np.random.Generator) -> np.ndarray:
    """A smooth random field in [0, 1] with features about ``scale_px`` pixels across."""
    h, w = shape
    small = rng.random((max(2, int(h / scale_px) + 2), max(2, int(w / scale_px) + 2))).astype(np.float32)
    return cv2.resize(small, (w, h), interpolation=cv2.INTER_CUBIC).clip(0, 1)


def fraction_mask(field: np.ndarray, region: np.ndarray, fraction: np.ndarray | float) -> np.ndarray:
    """Pixels of ``region`` whose field value is below the quantile ``fraction`` of the region.

    Thresholding a smooth field at a quantile gives patches covering exactly that fraction.
    ``fraction`` may be per pixel (several materials in one region): each pixel is compared
    with the quantile of the field at its own fraction.
    """
    out = np.zeros(field.shape, bool)
    if not region.any():
        return out
    values = np.sort(field[region])
    frac = np.broadcast_to(np.asarray(fraction, float), field.shape)[region]
    idx = np.clip((frac * len(values)).astype(int), 0, len(values) - 1)
    thresh = np.where(frac <= 0, -np.inf, np.where(frac >= 1, np.inf, values[idx]))
    out[region] = field[region] < thresh
    return out


def kinect_depth(z: np.ndarray, theta: np.ndarray, dropout: np.ndarray, see_through: np.ndarray,
                 z_behind: np.ndarray, shadowed: np.ndarray, rng: np.random.Generator,
                 params: KinectParams = KinectParams()) -> np.ndarray:
    """Turn an ideal depth map into a Kinect-v1 depth map (metres, 0 = no reading).

    Parameters
    ----------
    z : (H, W) float
        Ideal depth along the optical axis (0 where a ray hit nothing).
    theta : (H, W) float
        Angle between surface normal and the reversed ray (radians).
    dropout, see_through : (H, W) float
        Per-pixel fraction of the surface's material that returns nothing, or reads what lies
        behind it (glass), from :class:`~affordlearn.synth.materials.Material`.
    z_behind : (H, W) float
        Ideal depth of what lies behind the first surface (used where it is see-through).
    shadowed : (H, W) bool
        The projector cannot illuminate the point (the object's IR shadow).
    rng : numpy Generator
    """
    h, w = z.shape
    hit = z > 0

    # Material dropout: patches, not salt and pepper (the pattern is lost over whole areas).
    # The random fields are always drawn, so the noise stream does not depend on the materials.
    field = blob_field((h, w), params.blob_scale_px, rng)
    field2 = blob_field((h, w), params.blob_scale_px, rng)
    depth = z.astype(np.float32, copy=True)
    lossy = hit & (dropout > 0)
    if lossy.any():
        lost = fraction_mask(field, lossy, dropout)
        through_region = lossy & (see_through > 0) & ~lost
        rel = np.where(dropout < 1, see_through / np.maximum(1 - dropout, 1e-6), 0)
        through = fraction_mask(field2, through_region, np.clip(rel, 0, 1)) & (z_behind > 0)
        depth[through] = z_behind[through]
        depth[lost] = 0.0
    depth[shadowed] = 0.0

    # Grazing angles: the projected dots smear out and the matcher gives up.
    t0, t1 = np.deg2rad(params.grazing_start_deg), np.deg2rad(params.grazing_full_deg)
    p_graze = np.clip((theta - t0) / (t1 - t0), 0, 1)
    depth[rng.random((h, w), dtype=np.float32) < p_graze + params.speckle_dropout] = 0.0

    # Lateral noise: each pixel reports the depth of a pixel a random offset away.
    sigma_l = lateral_sigma_px(theta)
    dy = np.rint(rng.standard_normal((h, w), dtype=np.float32) * sigma_l).astype(np.int32)
    dx = np.rint(rng.standard_normal((h, w), dtype=np.float32) * sigma_l).astype(np.int32)
    rows = np.clip(np.arange(h, dtype=np.int32)[:, None] + dy, 0, h - 1)
    cols = np.clip(np.arange(w, dtype=np.int32)[None, :] + dx, 0, w - 1)
    flat = rows * w + cols
    depth = depth.ravel()[flat]
    theta = theta.ravel()[flat]

    # Axial noise, then the 1/8-pixel disparity steps and the working range.
    noisy = depth + rng.standard_normal((h, w), dtype=np.float32) * axial_sigma(depth, theta)
    noisy[depth <= 0] = 0.0
    noisy = quantise_disparity(noisy, params)
    noisy[(noisy < params.z_min_m) | (noisy > params.z_max_m)] = 0.0
    return noisy


def shift_image(image: np.ndarray, dx: int, dy: int, fill=0) -> np.ndarray:
    """Translate an image by whole pixels (misregistration), filling the uncovered border."""
    out = np.full_like(image, fill)
    h, w = image.shape[:2]
    ys, yd = (slice(0, h - dy), slice(dy, h)) if dy >= 0 else (slice(-dy, h), slice(0, h + dy))
    xs, xd = (slice(0, w - dx), slice(dx, w)) if dx >= 0 else (slice(-dx, w), slice(0, w + dx))
    out[yd, xd] = image[ys, xs]
    return out


def to_millimetres(depth_m: np.ndarray) -> np.ndarray:
    """uint16 millimetres, 0 = no reading."""
    return np.clip(np.rint(depth_m * 1000.0), 0, 65535).astype(np.uint16)
