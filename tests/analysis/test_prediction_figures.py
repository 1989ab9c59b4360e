"""The pictures of new captures: outline on the mask's boundary, image unchanged elsewhere, scores ranked."""

import cv2
import numpy as np
import pytest

from affordlearn.analysis import prediction_figures as pf
from affordlearn.analysis.prediction_figures import batch_contact_sheet, capture_picture

SCORES = {"rolling": 0.2, "handle_grasping": 0.9, "cutting": 0.55, "pounding": 0.1}


def _image(h=120, w=160):
    rng = np.random.default_rng(0)
    rgb = rng.integers(0, 200, size=(h, w, 3), dtype=np.uint8)  # never the outline's yellow
    mask = np.zeros((h, w), dtype=bool)
    mask[30:70, 40:110] = True
    return rgb, mask


def _inner_boundary(mask):
    eroded = cv2.erode(mask.astype(np.uint8), np.ones((3, 3), np.uint8), borderType=cv2.BORDER_CONSTANT, borderValue=0)
    return mask & ~eroded.astype(bool)


def test_the_outline_is_the_mask_boundary_and_the_rest_of_the_image_is_unchanged():
    rgb, mask = _image()
    picture = capture_picture(rgb, mask, SCORES, 0.5)
    image = picture[: rgb.shape[0], : rgb.shape[1]]
    changed = (image != rgb).any(axis=2)
    boundary = _inner_boundary(mask)
    # A rectangle's contour is exactly its border: 2 * (40 + 70) - 4 pixels, all yellow.
    assert changed.sum() == boundary.sum() == 216
    assert np.array_equal(changed, boundary)
    assert (image[boundary] == pf.OUTLINE).all()


def test_a_disc_is_outlined_only_on_its_own_boundary_pixels():
    rgb, _ = _image()
    mask = np.zeros(rgb.shape[:2], dtype=bool)
    cv2.circle(mask.view(np.uint8), (80, 60), 25, 1, -1)
    image = capture_picture(rgb, mask, SCORES, 0.5)[:120, :160]
    changed = (image != rgb).any(axis=2)
    assert changed.any() and not (changed & ~_inner_boundary(mask)).any()


def test_a_640_pixel_image_gets_a_2_pixel_outline_still_inside_the_object():
    rgb, mask = _image(h=480, w=640)
    mask[:] = False
    mask[100:300, 200:500] = True
    image = capture_picture(rgb, mask, SCORES, 0.5)[:480, :640]
    changed = (image != rgb).any(axis=2)
    band = mask & ~cv2.erode(mask.astype(np.uint8), np.ones((3, 3), np.uint8), iterations=2).astype(bool)
    assert np.array_equal(changed, band)  # 640 // 320 = 2 pixels, both on the object


def test_a_depth_sized_mask_is_resized_nearest_neighbour_onto_the_colour_image():
    rgb, mask = _image(h=120, w=160)
    small = mask[::2, ::2]  # the depth image at half the colour's size: the same rectangle
    assert np.array_equal(capture_picture(rgb, small, SCORES, 0.5), capture_picture(rgb, mask, SCORES, 0.5))


def test_the_panel_is_beside_the_image_and_the_image_keeps_its_size():
    rgb, mask = _image()
    picture = capture_picture(rgb, mask, SCORES, 0.5)
    assert picture.dtype == np.uint8 and picture.shape[0] >= rgb.shape[0] and picture.shape[1] > rgb.shape[1]
    panel = picture[:, rgb.shape[1] :]
    assert (panel != 255).any()  # text was written
    if picture.shape[0] > rgb.shape[0]:
        assert (picture[rgb.shape[0] :, : rgb.shape[1]] == 255).all()


def _rows_with_ink(panel, colour):
    """Row indices (from the top) of the panel where pixels of exactly ``colour`` are."""
    return np.flatnonzero((panel == np.array(colour, dtype=np.uint8)).all(axis=2).any(axis=1))


def test_predicted_affordances_are_listed_first_and_marked():
    rgb, mask = _image(h=240, w=160)
    panel = capture_picture(rgb, mask, SCORES, 0.5)[:, 160:]
    line = 20  # 240 // 6 (4 affordances, the header, one spare) capped at max(20, 240 // 20)
    marks = _rows_with_ink(panel, pf.MARK)
    # Row k's text stands on y = (k + 1.25) * line (the header is row 0); its mark is half a line
    # high. The two predicted (0.9, 0.55) are rows 1 and 2; nothing below is marked.
    assert marks.min() == int(1.75 * line) and marks.max() == int(3.25 * line)
    assert ((marks <= 2.25 * line) | (marks >= 2.75 * line)).all()
    # The ranking itself: highest first, ties by name.
    assert [n for n, _ in pf._ranked(SCORES)] == ["handle_grasping", "cutting", "rolling", "pounding"]
    assert [n for n, _ in pf._ranked({"b": 0.5, "a": 0.5, "c": 0.7})] == ["c", "a", "b"]


def test_nothing_is_marked_when_nothing_reaches_the_threshold():
    rgb, mask = _image()
    panel = capture_picture(rgb, mask, SCORES, 0.95)[:, 160:]
    assert _rows_with_ink(panel, pf.MARK).size == 0


def test_the_same_inputs_give_the_same_picture():
    rgb, mask = _image()
    assert np.array_equal(capture_picture(rgb, mask, SCORES, 0.5), capture_picture(rgb.copy(), mask.copy(), dict(SCORES), 0.5))


@pytest.mark.parametrize(
    "mask_shape, message",
    [((100, 160), "does not have the colour image's aspect"), ((60, 160), "does not have the colour image's aspect")],
)
def test_a_mask_of_another_aspect_is_refused(mask_shape, message):
    rgb, _ = _image()
    mask = np.ones(mask_shape, dtype=bool)
    with pytest.raises(ValueError, match=message):
        capture_picture(rgb, mask, SCORES, 0.5)


def test_bad_inputs_are_refused_with_a_reason():
    rgb, mask = _image()
    with pytest.raises(ValueError, match="no affordance scores"):
        capture_picture(rgb, mask, {}, 0.5)
    with pytest.raises(ValueError, match="mask is empty"):
        capture_picture(rgb, np.zeros_like(mask), SCORES, 0.5)
    with pytest.raises(ValueError, match="2-d image"):
        capture_picture(rgb, np.ones((120, 160, 3), dtype=bool), SCORES, 0.5)
    with pytest.raises(ValueError, match="RGB uint8"):
        capture_picture(rgb.astype(np.float32), mask, SCORES, 0.5)
    with pytest.raises(ValueError, match="finite"):
        capture_picture(rgb, mask, {"rolling": float("nan")}, 0.5)


def test_the_contact_sheet_tiles_every_picture_under_its_title():
    rgb, mask = _image()
    pictures = [capture_picture(rgb, mask, SCORES, t) for t in (0.1, 0.5, 0.95)]
    sheet = batch_contact_sheet(pictures, ["Mug001", "Mug002", "Mug003"])
    tile_h = pf.SHEET_TILE_HEIGHT + 22 + 4
    assert sheet.dtype == np.uint8 and sheet.shape[0] == tile_h  # one row of three
    tile_w = sheet.shape[1] // 3
    assert sheet.shape[1] == 3 * tile_w
    # Each tile holds its picture scaled to the sheet's height (below a dark title strip).
    for k, picture in enumerate(pictures):
        width = int(round(picture.shape[1] * pf.SHEET_TILE_HEIGHT / picture.shape[0]))
        expected = cv2.resize(picture, (width, pf.SHEET_TILE_HEIGHT), interpolation=cv2.INTER_AREA)
        tile = sheet[2 + 22 : 2 + 22 + pf.SHEET_TILE_HEIGHT, k * tile_w + 2 : k * tile_w + 2 + width]
        assert np.array_equal(tile, expected)
    many = batch_contact_sheet(pictures * 3, [f"c{k}" for k in range(9)])
    assert many.shape[0] == 2 * tile_h and many.shape[1] == pf.SHEET_COLUMNS * tile_w


def test_the_contact_sheet_refuses_mismatched_or_no_pictures():
    rgb, mask = _image()
    picture = capture_picture(rgb, mask, SCORES, 0.5)
    with pytest.raises(ValueError, match="1 pictures but 2 titles"):
        batch_contact_sheet([picture], ["a", "b"])
    with pytest.raises(ValueError, match="no pictures"):
        batch_contact_sheet([], [])
