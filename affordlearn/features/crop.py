"""The object's image patch: the bounding box of its mask, padded and clipped to the image.

The CNN embedding, the material classifier and the HoG group all look at this patch rather than
at the whole capture, so the table and the room behind the object do not dominate them.
"""

from __future__ import annotations

import numpy as np


def mask_bbox(mask: np.ndarray) -> tuple[int, int, int, int]:
    """Tight bounding box of the True pixels as ``(row0, row1, col0, col1)``, half-open.

    Raises
    ------
    ValueError
        When the mask has no True pixel (there is no object to crop).
    """
    mask = np.asarray(mask, dtype=bool)
    rows = np.flatnonzero(mask.any(axis=1))
    cols = np.flatnonzero(mask.any(axis=0))
    if len(rows) == 0:
        raise ValueError("object mask is empty")
    return int(rows[0]), int(rows[-1]) + 1, int(cols[0]), int(cols[-1]) + 1


def padded_bbox(mask: np.ndarray, pad: float = 0.1) -> tuple[int, int, int, int]:
    """Mask bounding box grown by ``pad`` times its size on every side, clipped to the image.

    Parameters
    ----------
    mask : ndarray of bool (H, W)
    pad : float
        Margin on each side as a fraction of the box height (rows) and width (columns).

    Returns
    -------
    (row0, row1, col0, col1) : half-open, inside the image.
    """
    height, width = np.shape(mask)[:2]
    r0, r1, c0, c1 = mask_bbox(mask)
    box_h, box_w = float(r1 - r0), float(c1 - c0)
    centre_r, centre_c = (r0 + r1) / 2.0, (c0 + c1) / 2.0
    half_h = box_h * (0.5 + pad)
    half_w = box_w * (0.5 + pad)
    row0 = max(0, int(np.floor(centre_r - half_h)))
    row1 = min(height, int(np.ceil(centre_r + half_h)))
    col0 = max(0, int(np.floor(centre_c - half_w)))
    col1 = min(width, int(np.ceil(centre_c + half_w)))
    return row0, row1, col0, col1


def object_crop(rgb: np.ndarray, mask: np.ndarray, pad: float = 0.1) -> np.ndarray:
    """The object's image patch: mask bounding box padded by ``pad`` per side, clipped.

    The CNN's 224 x 224 resize then stretches it (R-CNN's warp), and what lies round the object
    stays in it: a square crop and a neutral background were measured and not kept
    (docs/EXPERIMENTS.md).

    Parameters
    ----------
    rgb : ndarray of uint8 (H, W, 3)
    mask : ndarray of bool (H, W)
        The object's pixels; must have the image's height and width.
    pad : float
        Margin per side as a fraction of the box size (0.1 keeps a little context, which helps
        the CNN as in R-CNN's context padding).

    Returns
    -------
    ndarray of uint8 (h, w, 3), a copy (C-contiguous).
    """
    rgb = np.asarray(rgb)
    if rgb.shape[:2] != np.shape(mask)[:2]:
        raise ValueError(f"image is {rgb.shape[:2]} but mask is {np.shape(mask)[:2]}")
    r0, r1, c0, c1 = padded_bbox(mask, pad)
    return np.array(rgb[r0:r1, c0:c1], order="C")
