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
    r0, r1, c0, c1 = padded_bbox(mask, 0.0, square=True)
    assert (r0, r1, c0, c1) == (0, 90, 30, 130)  # grown to 100 rows about row 40, clipped at 0
    with pytest.raises(ValueError):
        object_crop(rgb, np.zeros((120, 160), dtype=bool))
    with pytest.raises(ValueError):
        object_crop(rgb, np.ones((10, 10), dtype=bool))


def test_neutral_background_paints_the_crop_beyond_the_mask_margin():
    from affordlearn.features.crop import BACKGROUND_MARGIN_PX, NEUTRAL_RGB

    rgb = np.full((120, 160, 3), 200, dtype=np.uint8)
    mask = mask_at((40, 80), (50, 110))
    kept = object_crop(rgb, mask, pad=0.25)
    crop = object_crop(rgb, mask, pad=0.25, background="neutral")
    assert crop.shape == kept.shape == (60, 90, 3)  # the same box: 10 rows and 15 columns of margin
    np.testing.assert_array_equal(kept, 200)
    inside = mask_at((10 - BACKGROUND_MARGIN_PX, 50 + BACKGROUND_MARGIN_PX),
                     (15 - BACKGROUND_MARGIN_PX, 75 + BACKGROUND_MARGIN_PX), shape=(60, 90))
    np.testing.assert_array_equal(crop[inside], 200)  # the object and 2 px round it
    np.testing.assert_array_equal(crop[~inside], np.broadcast_to(NEUTRAL_RGB, (int((~inside).sum()), 3)))
    # normalised as ImageNet's input, the neutral colour is (nearly) the zero input
    from affordlearn.features.cnn import IMAGENET_MEAN
    np.testing.assert_allclose(np.array(NEUTRAL_RGB) / 255.0, IMAGENET_MEAN, atol=0.002)
    assert rgb[0, 0, 0] == 200  # the image itself is untouched
    with pytest.raises(ValueError, match="background must be one of keep, neutral"):
        object_crop(rgb, mask, background="black")


def test_square_crop_keeps_the_objects_aspect_ratio_for_the_cnn():
    from affordlearn.features.cnn import INPUT_SIZE, imagenet_blob

    # a 20 x 100 px bar (a knife seen from above) in the middle of a 240 x 320 image
    rgb = np.zeros((240, 320, 3), dtype=np.uint8)
    mask = mask_at((110, 130), (110, 210), shape=(240, 320))
    rgb[mask] = 255
    box = object_crop(rgb, mask, pad=0.1, shape="box")
    square = object_crop(rgb, mask, pad=0.1, shape="square")
    assert box.shape == (24, 120, 3)  # 10 % of 20 rows and of 100 columns on each side
    assert square.shape == (120, 120, 3)  # grown to 100 x 100 about the box centre, then padded
    np.testing.assert_array_equal(square, rgb[60:180, 100:220])
    # resized to the CNN's input, the bar stays a bar in the square crop and fills the stretched one
    bright = [(imagenet_blob([crop])[0, 0] > 0).mean() for crop in (box, square)]
    assert bright[0] > 0.6
    assert abs(bright[1] - 20 * 100 / 120 ** 2) < 0.02
    assert INPUT_SIZE == 224
    # near the image's edge the square is clipped, as the box is
    corner = mask_at((0, 10), (280, 320), shape=(240, 320))
    assert object_crop(rgb, corner, pad=0.0, shape="square").shape == (25, 40, 3)
    with pytest.raises(ValueError, match="shape must be one of square, box"):
        object_crop(rgb, mask, shape="round")
