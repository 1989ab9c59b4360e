"""HoG block descriptors of the object's patch, and the object crop (known answers, invariants)."""

import cv2
import numpy as np
import pytest

from affordlearn.features.crop import mask_bbox, object_crop, padded_bbox
from affordlearn.features.hog import HOG_DIM, hog_cell_descriptors, square_object_patch


def mask_at(rows, cols, shape=(120, 160)):
    mask = np.zeros(shape, dtype=bool)
    mask[rows[0]:rows[1], cols[0]:cols[1]] = True
    return mask


def orientation_mass(descriptors):
    """Total mass per orientation bin, summed over blocks and their 2x2 cells."""
    return descriptors.reshape(-1, 4, 9).sum(axis=(0, 1))


def test_vertical_and_horizontal_edges_land_in_their_orientation_bins():
    mask = mask_at((30, 90), (50, 110))
    vertical_edge = np.zeros((120, 160, 3), dtype=np.uint8)
    vertical_edge[:, 80:] = 255
    mass = orientation_mass(hog_cell_descriptors(vertical_edge, mask))
    # A gradient along x has angle 0 (= 180 unsigned): shared by the first and last of 9 bins.
    assert mass[0] + mass[8] > 0.99 * mass.sum()
    horizontal_edge = np.zeros((120, 160, 3), dtype=np.uint8)
    horizontal_edge[60:] = 255
    mass = orientation_mass(hog_cell_descriptors(horizontal_edge, mask))
    assert mass[4] > 0.99 * mass.sum()  # 90 degrees: the bin 80-100


def test_only_blocks_overlapping_the_mask_are_kept():
    rgb = np.random.default_rng(0).integers(0, 255, (120, 160, 3), dtype=np.uint8)
    # A square mask fills the patch but for the 10% padding: every one of 11 x 11 blocks overlaps.
    full = hog_cell_descriptors(rgb, mask_at((20, 100), (40, 120)))
    assert full.shape == (121, HOG_DIM) and full.dtype == np.float32 and np.all(np.isfinite(full))
    # A thin vertical bar overlaps only the central block columns.
    bar = hog_cell_descriptors(rgb, mask_at((20, 100), (78, 82)))
    assert 11 <= len(bar) < 121 and len(bar) % 11 == 0


def test_descriptors_are_nearly_scale_invariant():
    rng = np.random.default_rng(1)
    small = cv2.GaussianBlur(rng.integers(0, 255, (120, 160, 3), dtype=np.uint8), (0, 0), 2.0)
    mask_small = mask_at((30, 90), (50, 110))
    big = cv2.resize(small, (320, 240), interpolation=cv2.INTER_CUBIC)
    mask_big = cv2.resize(mask_small.astype(np.uint8), (320, 240), interpolation=cv2.INTER_NEAREST) > 0
    a, b = hog_cell_descriptors(small, mask_small), hog_cell_descriptors(big, mask_big)
    assert a.shape == b.shape
    assert np.corrcoef(a.ravel(), b.ravel())[0, 1] > 0.9


def test_pixel_blocks_map_every_object_pixel_to_a_kept_block():
    rgb = np.random.default_rng(2).integers(0, 255, (120, 160, 3), dtype=np.uint8)
    mask = mask_at((10, 110), (60, 90))
    descriptors, pixel_blocks = hog_cell_descriptors(rgb, mask, return_pixel_blocks=True)
    assert pixel_blocks.shape == mask.shape
    assert np.all(pixel_blocks[~mask] == -1)
    assert pixel_blocks[mask].min() >= 0 and pixel_blocks[mask].max() < len(descriptors)
    # Pixels far apart vertically fall in different blocks.
    assert pixel_blocks[12, 75] != pixel_blocks[108, 75]


def test_object_at_the_image_corner_is_padded_not_distorted():
    rgb = np.random.default_rng(3).integers(0, 255, (120, 160, 3), dtype=np.uint8)
    mask = mask_at((0, 40), (140, 160))
    patch, fraction = square_object_patch(rgb, mask, 96)
    assert patch.shape == (96, 96, 3) and fraction.shape == (96, 96)
    assert 0.0 <= fraction.min() and fraction.max() <= 1.0
    descriptors = hog_cell_descriptors(rgb, mask)
    assert 0 < len(descriptors) <= 121 and np.all(np.isfinite(descriptors))


def test_same_input_gives_identical_descriptors_and_bad_input_is_rejected():
    rgb = np.random.default_rng(4).integers(0, 255, (120, 160, 3), dtype=np.uint8)
    mask = mask_at((30, 90), (50, 110))
    np.testing.assert_array_equal(hog_cell_descriptors(rgb, mask), hog_cell_descriptors(rgb.copy(), mask))
    with pytest.raises(ValueError):
        hog_cell_descriptors(rgb, np.zeros((120, 160), dtype=bool))
    with pytest.raises(ValueError):
        hog_cell_descriptors(rgb, mask, patch_size=100)
    with pytest.raises(ValueError):
        hog_cell_descriptors(rgb[:, :, 0], mask)


def test_object_crop_is_the_padded_clipped_bounding_box():
    rgb = np.arange(120 * 160 * 3, dtype=np.uint32).reshape(120, 160, 3).astype(np.uint8)
    mask = mask_at((20, 60), (30, 130))
    assert mask_bbox(mask) == (20, 60, 30, 130)
    # 10% of 40 rows = 4, of 100 columns = 10, on each side.
    assert padded_bbox(mask, 0.1) == (16, 64, 20, 140)
    np.testing.assert_array_equal(object_crop(rgb, mask, pad=0.1), rgb[16:64, 20:140])
    corner = mask_at((0, 10), (150, 160))
    assert padded_bbox(corner, 0.5) == (0, 15, 145, 160)
    with pytest.raises(ValueError):
        object_crop(rgb, np.zeros((120, 160), dtype=bool))
    with pytest.raises(ValueError):
        object_crop(rgb, np.ones((10, 10), dtype=bool))
