"""The object's image patch: the bounding box of its mask, padded and clipped to the image.

The CNN embedding, the material classifier and the HoG group all look at this patch rather than
at the whole capture, so the table and the room behind the object do not dominate them.
"""

from __future__ import annotations

import cv2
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


def padded_bbox(
    mask: np.ndarray, pad: float = 0.1, square: bool = False
) -> tuple[int, int, int, int]:
    """Mask bounding box grown by ``pad`` times its size on every side, clipped to the image.

    Parameters
    ----------
    mask : ndarray of bool (H, W)
    pad : float
        Margin on each side as a fraction of the box height (rows) and width (columns).
    square : bool
        Grow the shorter side to the longer one first (about the box centre), so that resizing
        the patch to a square does not distort gradient orientations (HoG).

    Returns
    -------
    (row0, row1, col0, col1) : half-open, inside the image.
    """
    height, width = np.shape(mask)[:2]
    r0, r1, c0, c1 = mask_bbox(mask)
    box_h, box_w = float(r1 - r0), float(c1 - c0)
    if square:
        box_h = box_w = max(box_h, box_w)
    centre_r, centre_c = (r0 + r1) / 2.0, (c0 + c1) / 2.0
    half_h = box_h * (0.5 + pad)
    half_w = box_w * (0.5 + pad)
    row0 = max(0, int(np.floor(centre_r - half_h)))
    row1 = min(height, int(np.ceil(centre_r + half_h)))
    col0 = max(0, int(np.floor(centre_c - half_w)))
    col1 = min(width, int(np.ceil(centre_c + half_w)))
    return row0, row1, col0, col1


#: ImageNet's mean colour (uint8 RGB): normalised, it is the CNN's zero input.
NEUTRAL_RGB = (124, 116, 104)
#: Object pixels are taken this far beyond the mask (px) when the background is neutralised: the
#: mask's edge misses a pixel or two of the object's silhouette, and colour and depth are shifted.
BACKGROUND_MARGIN_PX = 2


#: How the crop's box is shaped (``features.crop_shape``).
CROP_SHAPES = ("square", "box")
#: What the crop keeps beyond the object's mask (``features.crop_background``).
CROP_BACKGROUNDS = ("keep", "neutral")


def object_crop(rgb: np.ndarray, mask: np.ndarray, pad: float = 0.1, background: str = "keep",
                shape: str = "box") -> np.ndarray:
    """The object's image patch: mask bounding box padded by ``pad`` per side, clipped.

    Parameters
    ----------
    rgb : ndarray of uint8 (H, W, 3)
    mask : ndarray of bool (H, W)
        The object's pixels; must have the image's height and width.
    pad : float
        Margin per side as a fraction of the box size (0.1 keeps a little context, which helps
        the CNN as in R-CNN's context padding).
    background : {"keep", "neutral"}
        ``neutral`` paints every pixel farther than ``BACKGROUND_MARGIN_PX`` from the mask in
        ``NEUTRAL_RGB``, so that what the crop shows around the object (a table, a cloth) does
        not enter the CNN embedding or the material classifier.
    shape : {"box", "square"}
        ``square`` grows the box's shorter side to its longer one about the box centre before
        padding (:func:`padded_bbox`), so that the CNN's square input keeps the object's aspect
        ratio; ``box`` keeps the mask's box, which the resize to a square then stretches (a knife
        becomes as wide as it is long).

    Returns
    -------
    ndarray of uint8 (h, w, 3), a copy (C-contiguous).
    """
    rgb = np.asarray(rgb)
    if rgb.shape[:2] != np.shape(mask)[:2]:
        raise ValueError(f"image is {rgb.shape[:2]} but mask is {np.shape(mask)[:2]}")
    if background not in CROP_BACKGROUNDS:
        raise ValueError(f"background must be one of {', '.join(CROP_BACKGROUNDS)}, not {background!r}")
    if shape not in CROP_SHAPES:
        raise ValueError(f"shape must be one of {', '.join(CROP_SHAPES)}, not {shape!r}")
    r0, r1, c0, c1 = padded_bbox(mask, pad, square=shape == "square")
    crop = np.array(rgb[r0:r1, c0:c1], order="C")
    if background == "neutral":
        size = 2 * BACKGROUND_MARGIN_PX + 1
        near = cv2.dilate(np.asarray(mask[r0:r1, c0:c1], np.uint8), np.ones((size, size), np.uint8)) > 0
        crop[~near] = NEUTRAL_RGB
    return crop
