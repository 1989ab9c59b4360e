"""Render per-point values onto the capture's colour image (point splats through the camera).

Each object point is projected with the pinhole intrinsics of the capture, drawn as a small
disc coloured from blue (0) to red (1), nearer points over farther ones (a z-buffer), on top
of a dimmed copy of the colour image, and the result is cropped around the object.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np


def blue_red(values: np.ndarray) -> np.ndarray:
    """Colours for values in [0, 1]: pure blue at 0, pure red at 1, linear in between (uint8 RGB)."""
    v = np.clip(np.asarray(values, dtype=np.float64), 0.0, 1.0)[..., None]
    blue = np.array([0.0, 0.0, 255.0])
    red = np.array([255.0, 0.0, 0.0])
    return np.rint((1.0 - v) * blue + v * red).astype(np.uint8)


def project_to_image(xyz: np.ndarray, intrinsics: Mapping[str, float], image_shape: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    """Pinhole projection of camera-frame points to (row, col) pixel coordinates of an image.

    The intrinsics describe the depth camera (``width`` x ``height``); a colour image of another
    size gets the coordinates scaled to it.
    """
    xyz = np.asarray(xyz, dtype=np.float64)
    z = xyz[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        col = intrinsics["fx"] * xyz[:, 0] / z + intrinsics["cx"]
        row = intrinsics["fy"] * xyz[:, 1] / z + intrinsics["cy"]
    height, width = image_shape[:2]
    col = col * (width / float(intrinsics.get("width", width)))
    row = row * (height / float(intrinsics.get("height", height)))
    return row, col


def auto_splat_radius(rows: np.ndarray, cols: np.ndarray, max_radius: int = 6) -> int:
    """A disc radius (pixels) that closes the gaps between neighbouring projected points."""
    from scipy.spatial import cKDTree

    points = np.column_stack([rows, cols])
    if len(points) < 2:
        return 1
    distances, _ = cKDTree(points).query(points, k=2)
    spacing = float(np.median(distances[:, 1]))
    return int(np.clip(np.ceil(0.75 * spacing), 1, max_radius))


def splat(image: np.ndarray, rows: np.ndarray, cols: np.ndarray, depth: np.ndarray, colours: np.ndarray, radius: int) -> np.ndarray:
    """Draw each point as a disc of ``radius`` pixels, nearest point winning every pixel.

    Returns a new image; points outside the image or with non-positive depth are ignored.
    """
    out = np.array(image, copy=True)
    height, width = out.shape[:2]
    r0 = np.rint(np.asarray(rows, dtype=np.float64))
    c0 = np.rint(np.asarray(cols, dtype=np.float64))
    depth = np.asarray(depth, dtype=np.float64)
    valid = np.isfinite(r0) & np.isfinite(c0) & np.isfinite(depth) & (depth > 0)
    r0, c0, depth, colours = r0[valid].astype(np.int64), c0[valid].astype(np.int64), depth[valid], colours[valid]
    dr, dc = np.mgrid[-radius : radius + 1, -radius : radius + 1]
    disc = dr**2 + dc**2 <= radius**2 + 0.5
    dr, dc = dr[disc], dc[disc]
    rr = (r0[:, None] + dr[None, :]).ravel()
    cc = (c0[:, None] + dc[None, :]).ravel()
    zz = np.repeat(depth, dr.size)
    point = np.repeat(np.arange(r0.size), dr.size)
    inside = (rr >= 0) & (rr < height) & (cc >= 0) & (cc < width)
    pixel = rr[inside] * width + cc[inside]
    zz, point = zz[inside], point[inside]
    # Z-buffer: sort by pixel then depth (then point index, for determinism); keep the first.
    order = np.lexsort((point, zz, pixel))
    pixel, point = pixel[order], point[order]
    first = np.ones(pixel.size, dtype=bool)
    first[1:] = pixel[1:] != pixel[:-1]
    flat = out.reshape(height * width, -1)
    flat[pixel[first]] = colours[point[first]]
    return out


def dim_image(rgb: np.ndarray, brightness: float = 0.45, saturation: float = 0.3) -> np.ndarray:
    """A darker, desaturated copy so coloured splats stand out (uint8 RGB)."""
    rgb = np.asarray(rgb, dtype=np.float64)
    grey = rgb.mean(axis=2, keepdims=True)
    mixed = saturation * rgb + (1.0 - saturation) * grey
    return np.clip(np.rint(brightness * mixed), 0, 255).astype(np.uint8)


def crop_box(rows: np.ndarray, cols: np.ndarray, image_shape: tuple[int, int], margin: float = 0.25, min_size: int = 64) -> tuple[int, int, int, int]:
    """(row0, row1, col0, col1) around the points, padded by ``margin`` x their larger extent, clipped.

    The padding is the same on both axes, so an elongated object keeps a tight box instead of
    a square full of table.
    """
    height, width = image_shape[:2]
    ok = np.isfinite(rows) & np.isfinite(cols)
    if not ok.any():
        return 0, height, 0, width
    r_lo, r_hi = float(rows[ok].min()), float(rows[ok].max())
    c_lo, c_hi = float(cols[ok].min()), float(cols[ok].max())
    pad = margin * max(r_hi - r_lo, c_hi - c_lo)

    def span(lo: float, hi: float, limit: int) -> tuple[int, int]:
        half = max((hi - lo) / 2.0 + pad, min_size / 2.0)
        mid = (lo + hi) / 2.0
        start = int(np.clip(np.floor(mid - half), 0, limit - 1))
        stop = int(np.clip(np.ceil(mid + half), start + 1, limit))
        return start, stop

    r0, r1 = span(r_lo, r_hi, height)
    c0, c1 = span(c_lo, c_hi, width)
    return r0, r1, c0, c1


def render_importance(
    rgb: np.ndarray,
    xyz: np.ndarray,
    importance: np.ndarray,
    intrinsics: Mapping[str, float],
    radius: int | None = None,
    brightness: float = 0.45,
    margin: float = 0.25,
    crop: bool = True,
    min_side_px: int = 0,
) -> np.ndarray:
    """The object's points coloured by importance (blue 0 .. red 1) over the dimmed colour image.

    Parameters
    ----------
    rgb : uint8 ndarray (H, W, 3)
    xyz : ndarray (n, 3)
        Object points in the camera frame [m].
    importance : ndarray (n,)
        Values in [0, 1].
    intrinsics : mapping with fx, fy, cx, cy (and width, height of the depth image)
    radius : int, optional
        Splat radius in output pixels; by default from the spacing of the projected points.
    crop : bool
        Cut the image to the object's box (padded by ``margin`` x its larger extent).
    min_side_px : int
        Render small objects larger: the (cropped) image is upsampled until its longer side has
        at least this many pixels, and the points are splatted at that resolution (sharper than
        enlarging the finished image).

    Returns
    -------
    uint8 ndarray (h, w, 3)
    """
    import cv2

    rgb = np.asarray(rgb)
    if rgb.ndim != 3 or rgb.shape[2] != 3:
        raise ValueError(f"expected an RGB image (H, W, 3), got shape {rgb.shape}")
    xyz = np.asarray(xyz, dtype=np.float64)
    importance = np.asarray(importance, dtype=np.float64)
    if xyz.shape != (importance.size, 3):
        raise ValueError(f"{importance.size} importance values for points of shape {xyz.shape}")
    rows, cols = project_to_image(xyz, intrinsics, rgb.shape)
    r0, r1, c0, c1 = crop_box(rows, cols, rgb.shape, margin) if crop else (0, rgb.shape[0], 0, rgb.shape[1])
    base = dim_image(rgb[r0:r1, c0:c1], brightness)
    scale = max(1.0, float(min_side_px) / max(r1 - r0, c1 - c0)) if min_side_px else 1.0
    if scale > 1.0:
        size = (int(round((c1 - c0) * scale)), int(round((r1 - r0) * scale)))
        base = cv2.resize(base, size, interpolation=cv2.INTER_LINEAR)
    # pixel centres: source pixel i spans [i, i+1) and lands on [(i) * scale, (i+1) * scale)
    rows = (rows - r0 + 0.5) * scale - 0.5
    cols = (cols - c0 + 0.5) * scale - 0.5
    if radius is None:
        ok = np.isfinite(rows) & np.isfinite(cols)
        radius = auto_splat_radius(rows[ok], cols[ok], max_radius=int(np.ceil(6 * scale)))
    return splat(base, rows, cols, xyz[:, 2], blue_red(importance), radius)
