"""HoG block descriptors of the object's image patch (Dalal and Triggs 2005), for the HoG group.

The object's patch is the square around its mask bounding box (padded; parts outside the image
are filled by edge replication) resized to ``patch_size`` x ``patch_size``, so every capture
gives blocks at the same scale relative to the object and resizing never distorts gradient
orientations. OpenCV's ``HOGDescriptor`` computes the standard descriptor (8x8-pixel cells,
16x16 blocks of 2x2 cells at a stride of 8 pixels, 9 unsigned orientation bins, L2-Hys block
normalisation); each block's 36 values are one "cell descriptor" of the bag of words. Only the
blocks that overlap the (resized) mask are kept: the paper notes HoG "uses patches overlapping
the image", so this is the one group not restricted to the object's pixels.
"""

from __future__ import annotations

import cv2
import numpy as np

from affordlearn.features.crop import mask_bbox
from affordlearn.features.image import checked_image_and_mask

CELL_SIZE = 8
BLOCK_SIZE = 16
BLOCK_STRIDE = 8
N_ORIENTATIONS = 9
HOG_DIM = (BLOCK_SIZE // CELL_SIZE) ** 2 * N_ORIENTATIONS


def square_patch_box(mask: np.ndarray, pad: float = 0.1) -> tuple[int, int, int]:
    """Top-left corner and side ``(row0, col0, side)`` of the padded square around the mask.

    The square may extend beyond the image; ``square_object_patch`` fills that part.
    """
    r0, r1, c0, c1 = mask_bbox(mask)
    side = int(np.ceil(max(r1 - r0, c1 - c0) * (1.0 + 2.0 * pad)))
    side = max(side, 1)
    row0 = int(np.floor((r0 + r1 - side) / 2.0))
    col0 = int(np.floor((c0 + c1 - side) / 2.0))
    return row0, col0, side


def square_object_patch(
    image: np.ndarray, mask: np.ndarray, patch_size: int, pad: float = 0.1
) -> tuple[np.ndarray, np.ndarray]:
    """Square object patch of the image and the fraction of mask in each patch pixel.

    Returns
    -------
    patch : ndarray (patch_size, patch_size, ...) of the image's dtype
    mask_fraction : float32 (patch_size, patch_size), in [0, 1]
    """
    height, width = np.shape(mask)
    row0, col0, side = square_patch_box(mask, pad)
    top, left = max(0, -row0), max(0, -col0)
    bottom, right = max(0, row0 + side - height), max(0, col0 + side - width)
    rows = slice(max(0, row0), min(height, row0 + side))
    cols = slice(max(0, col0), min(width, col0 + side))
    image_part = cv2.copyMakeBorder(np.ascontiguousarray(image[rows, cols]), top, bottom, left, right,
                                    cv2.BORDER_REPLICATE)
    mask_part = cv2.copyMakeBorder(np.ascontiguousarray(mask[rows, cols], dtype=np.float32), top, bottom,
                                   left, right, cv2.BORDER_CONSTANT, value=0.0)
    # INTER_AREA averages when shrinking (no aliasing) and interpolates when enlarging.
    patch = cv2.resize(image_part, (patch_size, patch_size), interpolation=cv2.INTER_AREA)
    mask_fraction = cv2.resize(mask_part, (patch_size, patch_size), interpolation=cv2.INTER_AREA)
    return patch, np.clip(mask_fraction, 0.0, 1.0)


def _block_origins(patch_size: int) -> tuple[np.ndarray, np.ndarray]:
    starts = np.arange(0, patch_size - BLOCK_SIZE + 1, BLOCK_STRIDE)
    # OpenCV orders the blocks of a window column-major: x outer, y inner.
    block_x, block_y = np.meshgrid(starts, starts, indexing="ij")
    return block_y.ravel(), block_x.ravel()


def hog_cell_descriptors(
    rgb: np.ndarray,
    mask: np.ndarray,
    patch_size: int = 96,
    pad: float = 0.1,
    return_pixel_blocks: bool = False,
):
    """HoG block descriptors of the object's square image patch, for blocks overlapping the mask.

    Parameters
    ----------
    rgb : ndarray of uint8 (H, W, 3)
    mask : ndarray of bool (H, W)
        The object's pixels (must not be empty).
    patch_size : int
        Side of the resized square patch in pixels; a multiple of 8, at least 16.
    pad : float
        Margin around the mask bounding box per side, as a fraction of its longer side.
    return_pixel_blocks : bool
        Also return, for every image pixel, the row of the returned descriptors whose block
        centre is nearest to it in the patch (-1 outside the mask or for a dropped block).

    Returns
    -------
    descriptors : float32 (n_blocks_kept, 36)
    pixel_blocks : int32 (H, W), only when ``return_pixel_blocks``
    """
    rgb, mask = checked_image_and_mask(rgb, mask)
    if patch_size % CELL_SIZE or patch_size < BLOCK_SIZE:
        raise ValueError(f"patch_size must be a multiple of {CELL_SIZE} and >= {BLOCK_SIZE}, got {patch_size}")
    patch, mask_fraction = square_object_patch(rgb, mask, patch_size, pad)
    hog = cv2.HOGDescriptor((patch_size, patch_size), (BLOCK_SIZE, BLOCK_SIZE), (BLOCK_STRIDE, BLOCK_STRIDE),
                            (CELL_SIZE, CELL_SIZE), N_ORIENTATIONS)
    # With several channels OpenCV takes, per pixel, the channel of largest gradient.
    all_blocks = hog.compute(patch).reshape(-1, HOG_DIM)
    block_y, block_x = _block_origins(patch_size)
    integral = cv2.integral(mask_fraction.astype(np.float64))
    mask_in_block = (integral[block_y + BLOCK_SIZE, block_x + BLOCK_SIZE] - integral[block_y, block_x + BLOCK_SIZE]
                     - integral[block_y + BLOCK_SIZE, block_x] + integral[block_y, block_x])
    keep = mask_in_block > 1e-6
    descriptors = np.ascontiguousarray(all_blocks[keep], dtype=np.float32)
    if not return_pixel_blocks:
        return descriptors

    row_of_block = np.full(len(keep), -1, dtype=np.int32)
    row_of_block[keep] = np.arange(int(keep.sum()), dtype=np.int32)
    row0, col0, side = square_patch_box(mask, pad)
    pixel_r, pixel_c = np.nonzero(mask)
    scale = patch_size / side
    patch_r = (pixel_r - row0 + 0.5) * scale
    patch_c = (pixel_c - col0 + 0.5) * scale
    n_per_axis = (patch_size - BLOCK_SIZE) // BLOCK_STRIDE + 1
    # Nearest block centre along each axis (centres at start + BLOCK_SIZE / 2).
    by = np.clip(np.rint((patch_r - BLOCK_SIZE / 2) / BLOCK_STRIDE), 0, n_per_axis - 1).astype(np.int64)
    bx = np.clip(np.rint((patch_c - BLOCK_SIZE / 2) / BLOCK_STRIDE), 0, n_per_axis - 1).astype(np.int64)
    pixel_blocks = np.full(mask.shape, -1, dtype=np.int32)
    pixel_blocks[pixel_r, pixel_c] = row_of_block[bx * n_per_axis + by]
    return descriptors, pixel_blocks
