"""What a person looks at after ``predict``: each new capture with its object outlined and its scores.

:func:`capture_picture` draws one capture: the colour image, the segmented object's outline
(OpenCV contours of the mask) and, beside it, a panel listing every affordance with its score,
highest first, so the predicted ones (score at or above the threshold) come first, marked with a
filled square and dark bold text, the rest grey. Where every score
lies in [0, 1] each row has a bar with a tick at the threshold. :func:`batch_contact_sheet` tiles
such pictures, each under its title, with :func:`affordlearn.sheets.tile_grid`.

Images are RGB uint8 (as ``capture.io.read_rgb`` gives and ``write_png`` writes).
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from affordlearn.sheets import tile_grid
from affordlearn.text import display_name

FONT = cv2.FONT_HERSHEY_SIMPLEX
OUTLINE = (255, 255, 0)          # yellow: stands out on cloth, tables and most objects
PREDICTED = (20, 20, 20)
NOT_PREDICTED = (140, 140, 140)
MARK = (0, 150, 60)
BAR = (70, 110, 170)
PANEL = (255, 255, 255)
#: A mask whose height/width ratio differs from the colour image's by more than this (relative)
#: does not show the same view: stretching it would outline the wrong pixels.
ASPECT_TOLERANCE = 0.02
#: Contact-sheet tiles: each picture scaled to this height, this many to a row.
SHEET_TILE_HEIGHT = 320
SHEET_COLUMNS = 6


def _colour_mask(mask: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """The mask (bool, any size of the same aspect) in the colour image's ``shape``, nearest-neighbour."""
    mask = np.asarray(mask)
    if mask.ndim != 2 or min(mask.shape) == 0:
        raise ValueError(f"mask must be a 2-d image, got shape {mask.shape}")
    h, w = shape
    if mask.shape != (h, w):
        ratio = (mask.shape[0] / mask.shape[1]) / (h / w)
        if abs(ratio - 1.0) > ASPECT_TOLERANCE:
            raise ValueError(
                f"mask of {mask.shape[1]}x{mask.shape[0]} does not have the colour image's aspect "
                f"({w}x{h}): it cannot be resized onto it"
            )
        mask = cv2.resize(mask.astype(np.uint8), (w, h), interpolation=cv2.INTER_NEAREST)
    mask = mask.astype(bool)
    if not mask.any():
        raise ValueError("mask is empty: no object pixels to outline")
    return mask


def _ranked(scores: dict[str, float]) -> list[tuple[str, float]]:
    """(affordance, score), highest score first, ties by name (so the order is fixed)."""
    if not scores:
        raise ValueError("no affordance scores to show")
    ranked = []
    for name, value in scores.items():
        value = float(value)
        if not math.isfinite(value):
            raise ValueError(f"score of {name!r} is {value}: expected a finite number")
        ranked.append((str(name), value))
    return sorted(ranked, key=lambda item: (-item[1], item[0]))


def _panel(ranked: list[tuple[str, float]], threshold: float, height: int) -> np.ndarray:
    """White panel: a header, then one row per affordance (mark, name, score, bar)."""
    n_rows = len(ranked) + 1
    line = int(np.clip(height // (n_rows + 1), 12, max(20, height // 20)))
    scale = cv2.getFontScaleFromHeight(FONT, int(round(0.5 * line)), 1)
    bars = all(0.0 <= s <= 1.0 for _, s in ranked) and 0.0 <= threshold <= 1.0
    names = [display_name(name) for name, _ in ranked]
    values = [f"{score:.2f}" for _, score in ranked]
    header = f"predicted: score >= {threshold:.2f}"
    width_of = lambda text: cv2.getTextSize(text, FONT, scale, 2)[0][0]  # noqa: E731
    pad = max(4, line // 3)
    name_x = pad + line                                  # after the mark
    value_x = name_x + max(map(width_of, names)) + pad   # scores in a column of their own
    bar_x = value_x + max(map(width_of, values)) + pad
    bar_w = 3 * line if bars else 0
    width = max(bar_x + bar_w, pad + width_of(header)) + pad
    panel = np.full((max(height, line * (n_rows + 1)), width, 3), PANEL, dtype=np.uint8)
    baseline = lambda row: int((row + 1) * line + 0.25 * line)  # noqa: E731 (row 0 is the header)
    cv2.putText(panel, header, (pad, baseline(0)), FONT, scale, PREDICTED, 1, cv2.LINE_AA)
    for row, ((_, score), name, value) in enumerate(zip(ranked, names, values), start=1):
        y = baseline(row)
        predicted = score >= threshold
        colour, weight = (PREDICTED, 2) if predicted else (NOT_PREDICTED, 1)
        if predicted:
            side = int(0.5 * line)
            cv2.rectangle(panel, (pad, y - side), (pad + side, y), MARK, -1)
        cv2.putText(panel, name, (name_x, y), FONT, scale, colour, weight, cv2.LINE_AA)
        cv2.putText(panel, value, (value_x, y), FONT, scale, colour, weight, cv2.LINE_AA)
        if bars:
            top, bottom = y - int(0.5 * line), y
            cv2.rectangle(panel, (bar_x, top), (bar_x + bar_w, bottom), NOT_PREDICTED, 1)
            cv2.rectangle(panel, (bar_x, top), (bar_x + int(round(score * bar_w)), bottom),
                          BAR if predicted else NOT_PREDICTED, -1)
            tick = bar_x + int(round(threshold * bar_w))
            cv2.line(panel, (tick, top - 2), (tick, bottom + 2), (200, 0, 0), 1)
    return panel


def capture_picture(rgb: np.ndarray, mask: np.ndarray, scores: dict[str, float], threshold: float) -> np.ndarray:
    """One capture for a person: ``rgb`` with the object outlined and, to its right, its scores.

    Parameters
    ----------
    rgb : ndarray (H, W, 3) uint8
        The colour image (RGB).
    mask : ndarray (h, w) bool
        The segmented object, in the colour image's size or another of the same aspect (the
        depth image's): resized nearest-neighbour.
    scores : dict
        Affordance name -> score (finite).
    threshold : float
        An affordance is predicted when its score is at least this.

    Returns
    -------
    ndarray (max(H, panel height), W + panel width, 3) uint8
        The colour image is at the top left, unchanged except on the outline (drawn on the mask's
        own boundary pixels and inside them: width // 320 pixels wide, at least 1);
        the panel is to its right; white fills below the image if the panel is the taller.
    """
    rgb = np.asarray(rgb)
    if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
        raise ValueError(f"expected an RGB uint8 image (H, W, 3), got {rgb.dtype} of shape {rgb.shape}")
    mask = _colour_mask(mask, rgb.shape[:2])
    ranked = _ranked(scores)
    picture = rgb.copy()
    contours, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    thickness = max(1, rgb.shape[1] // 320)
    outline = np.zeros(mask.shape, dtype=np.uint8)
    cv2.drawContours(outline, contours, -1, 1, 1, cv2.LINE_8)
    if thickness > 1:
        # Widened inwards only (a thick cv2 line is centred on the contour, half off the object).
        outline = cv2.dilate(outline, np.ones((3, 3), np.uint8), iterations=thickness - 1) * mask
    picture[outline > 0] = OUTLINE
    panel = _panel(ranked, float(threshold), rgb.shape[0])
    height = max(picture.shape[0], panel.shape[0])
    out = np.full((height, picture.shape[1] + panel.shape[1], 3), PANEL, dtype=np.uint8)
    out[: picture.shape[0], : picture.shape[1]] = picture
    out[: panel.shape[0], picture.shape[1] :] = panel
    return out


def batch_contact_sheet(pictures: list[np.ndarray], titles: list[str]) -> np.ndarray:
    """The batch at a glance: every picture scaled to one height, under its title, in rows.

    Tiles are ``SHEET_TILE_HEIGHT`` pixels high (plus the title strip) and as wide as the widest
    scaled picture (narrower ones padded white on the right), ``SHEET_COLUMNS`` to a row.
    """
    if len(pictures) != len(titles):
        raise ValueError(f"{len(pictures)} pictures but {len(titles)} titles")
    if not pictures:
        raise ValueError("no pictures for the contact sheet")
    scaled = []
    for picture in pictures:
        picture = np.asarray(picture)
        if picture.ndim != 3 or picture.shape[2] != 3 or picture.dtype != np.uint8:
            raise ValueError(f"expected RGB uint8 pictures (H, W, 3), got {picture.dtype} of shape {picture.shape}")
        width = max(1, int(round(picture.shape[1] * SHEET_TILE_HEIGHT / picture.shape[0])))
        scaled.append(cv2.resize(picture, (width, SHEET_TILE_HEIGHT), interpolation=cv2.INTER_AREA))
    title_h = 22
    tile_w = max(p.shape[1] for p in scaled)
    tiles = []
    for picture, title in zip(scaled, titles):
        tile = np.full((title_h + SHEET_TILE_HEIGHT, tile_w, 3), PANEL, dtype=np.uint8)
        tile[:title_h] = (40, 40, 40)
        cv2.putText(tile, str(title), (4, title_h - 6), FONT, 0.5, (255, 255, 255), 1, cv2.LINE_AA)
        tile[title_h:, : picture.shape[1]] = picture
        tiles.append(cv2.copyMakeBorder(tile, 2, 2, 2, 2, cv2.BORDER_CONSTANT, value=PANEL))
    return tile_grid(tiles, SHEET_COLUMNS, background=255)
