"""Pixel histogram groups: gradient orders, brightness, colour chart, colour stats (known answers)."""

import numpy as np
import pytest

from affordlearn.features.image import (
    BRIGHTNESS_BIN_EDGES,
    COLOR_CHART_LAB,
    GRADIENT_BIN_EDGES,
    N_COLORS,
    PIXEL_GROUPS,
    color_stats,
    gradient_magnitudes,
    pixel_histogram_groups,
    quantize_colors,
    rgb_to_lab,
)

WIDTHS = {"intensity_grad1": 11, "intensity_grad2": 11, "intensity_grad3": 11, "brightness": 11,
          "color_quantization": 32}


def box_mask(height=120, width=160, rows=(30, 90), cols=(40, 120)):
    mask = np.zeros((height, width), dtype=bool)
    mask[rows[0]:rows[1], cols[0]:cols[1]] = True
    return mask


def textured_image(seed=0, height=120, width=160):
    rng = np.random.default_rng(seed)
    yy, xx = np.mgrid[0:height, 0:width]
    base = 127 + 60 * np.sin(xx / 7.0) * np.cos(yy / 11.0)
    rgb = np.stack([base, base * 0.8 + 30, 255 - base], axis=2) + rng.normal(0, 8, (height, width, 3))
    return np.clip(rgb, 0, 255).astype(np.uint8)


def test_groups_have_stated_widths_sum_to_one_and_codes_match_histograms():
    rgb, mask = textured_image(), box_mask()
    groups = pixel_histogram_groups(rgb, mask)
    assert tuple(groups) == PIXEL_GROUPS
    for name, (hist, codes) in groups.items():
        assert hist.shape == (WIDTHS[name],) and hist.dtype == np.float64
        assert np.all(np.isfinite(hist)) and hist.sum() == pytest.approx(1.0)
        assert codes.shape == mask.shape and codes.dtype == np.int16
        assert np.all(codes[~mask] == -1)
        assert codes[mask].min() >= 0 and codes[mask].max() < WIDTHS[name]
        np.testing.assert_allclose(np.bincount(codes[mask], minlength=WIDTHS[name]) / mask.sum(), hist)
    # A textured image spreads over several gradient bins (edges are not degenerate).
    assert np.count_nonzero(groups["intensity_grad1"][0]) >= 4


def test_constant_image_puts_all_gradient_mass_in_the_lowest_bin():
    rgb = np.full((120, 160, 3), 128, dtype=np.uint8)
    groups = pixel_histogram_groups(rgb, box_mask())
    for name in ("intensity_grad1", "intensity_grad2", "intensity_grad3"):
        expected = np.zeros(11)
        expected[0] = 1.0
        np.testing.assert_array_equal(groups[name][0], expected)
    # Grey 128 lies in brightness bin floor(128 * 11 / 256) = 5.
    assert groups["brightness"][0][5] == 1.0


def test_brightness_bins_black_and_white_halves():
    rgb = np.zeros((120, 160, 3), dtype=np.uint8)
    rgb[:, 80:] = 255
    hist, codes = pixel_histogram_groups(rgb, box_mask())["brightness"]
    assert hist[0] == pytest.approx(0.5) and hist[10] == pytest.approx(0.5)
    assert codes[50, 60] == 0 and codes[50, 100] == 10
    assert len(BRIGHTNESS_BIN_EDGES) == 10 and np.all(np.diff(BRIGHTNESS_BIN_EDGES) > 0)


@pytest.mark.parametrize("order", [1, 2, 3])
def test_gradient_magnitude_is_exact_on_polynomials_in_any_direction(order):
    # I = a * t^k / k! along direction theta: the k-th derivative tensor has Frobenius norm a.
    a = 1e-3
    yy, xx = np.mgrid[0:64, 0:64].astype(np.float64)
    for theta in (0.0, np.pi / 4, 1.0):
        t = (xx - 32) * np.cos(theta) + (yy - 32) * np.sin(theta)
        image = a * t**order / [1, 1, 2, 6][order]
        magnitudes = gradient_magnitudes(image)
        assert magnitudes[order - 1][32, 32] == pytest.approx(a, rel=1e-3)
        # Higher orders vanish on a polynomial of lower degree.
        for higher in range(order, 3):
            assert magnitudes[higher][32, 32] == pytest.approx(0.0, abs=1e-6 * a + 1e-9)


def test_full_contrast_step_edge_reaches_the_top_bin_and_flat_parts_the_lowest():
    rgb = np.zeros((120, 160, 3), dtype=np.uint8)
    rgb[:, 80:] = 255
    groups = pixel_histogram_groups(rgb, box_mask())
    for name in ("intensity_grad1", "intensity_grad3"):
        codes = groups[name][1]
        assert codes[50, 79:81].max() == 10 or codes[50, 78:82].max() == 10
        assert codes[50, 45] == 0 and codes[50, 115] == 0
    assert groups["intensity_grad2"][1][50, 78:82].max() == 10
    for edges in GRADIENT_BIN_EDGES:
        assert len(edges) == 10 and np.all(np.diff(edges) > 0) and edges[0] > 0


def test_values_do_not_depend_on_the_bounding_box_shortcut():
    rgb, mask = textured_image(1), box_mask()
    groups = pixel_histogram_groups(rgb, mask)
    gray = (rgb.astype(np.float64) @ [0.299, 0.587, 0.114]).round() / 255.0
    full = gradient_magnitudes(gray)
    for k in range(3):
        expected = np.searchsorted(GRADIENT_BIN_EDGES[k], full[k][mask], side="right")
        agree = np.mean(expected == groups[f"intensity_grad{k + 1}"][1][mask])
        assert agree > 0.995  # luma rounding may move a few pixels across an edge


def test_pure_colours_map_to_their_nearest_chart_entries():
    # Reference CIELab of sRGB red (D65): (53.24, 80.09, 67.20); nearest chart entry is the
    # 45-degree hue at L* = 55, index 8 + 3 * 1 + 1 = 12.
    red_lab = np.array([53.24, 80.09, 67.20])
    np.testing.assert_allclose(rgb_to_lab(np.array([255, 0, 0], dtype=np.uint8)), red_lab, atol=0.1)
    nearest = int(np.argmin(np.linalg.norm(COLOR_CHART_LAB - red_lab, axis=1)))
    assert nearest == 12
    rgb = np.zeros((120, 160, 3), dtype=np.uint8)
    rgb[:] = (255, 0, 0)
    hist, codes = pixel_histogram_groups(rgb, box_mask())["color_quantization"]
    assert hist[12] == 1.0 and np.all(codes[box_mask()] == 12)
    assert quantize_colors(np.array([[0, 0, 0], [255, 255, 255], [128, 128, 128]], dtype=np.uint8)).tolist() == [0, 7, 4]
    # Blue (hue ~306 degrees in CIELab) goes to the 315-degree family (indices 29-31).
    assert 29 <= quantize_colors(np.array([0, 0, 255], dtype=np.uint8)) <= 31


def test_chart_has_32_distinct_entries_greys_then_hues():
    assert COLOR_CHART_LAB.shape == (N_COLORS, 3)
    assert len(np.unique(COLOR_CHART_LAB.round(6), axis=0)) == N_COLORS
    assert np.all(COLOR_CHART_LAB[:8, 1:] == 0) and np.all(np.diff(COLOR_CHART_LAB[:8, 0]) > 0)
    chroma = np.hypot(COLOR_CHART_LAB[8:, 1], COLOR_CHART_LAB[8:, 2])
    np.testing.assert_allclose(chroma, 35.0)


def test_color_stats_known_answers():
    two = np.array([3] * 50 + [7] * 50, dtype=np.int16)
    np.testing.assert_allclose(color_stats(two), [np.log(2.0), 5.0, 2.0])
    np.testing.assert_allclose(color_stats(np.full(10, 9)), [0.0, 9.0, 0.0])
    # -1 marks "no pixel" in a codes image and is ignored.
    np.testing.assert_allclose(color_stats(np.array([[-1, 3], [7, -1]])), [np.log(2.0), 5.0, 2.0])
    np.testing.assert_array_equal(color_stats(np.array([-1, -1])), np.zeros(3))
    uniform = np.arange(32)
    assert color_stats(uniform)[0] == pytest.approx(np.log(32))


def test_empty_mask_gives_zero_histograms_and_no_codes():
    groups = pixel_histogram_groups(textured_image(), np.zeros((120, 160), dtype=bool))
    for name, (hist, codes) in groups.items():
        assert hist.shape == (WIDTHS[name],) and not hist.any() and np.all(codes == -1)


def test_mask_touching_the_image_border():
    rgb = textured_image(2)
    mask = box_mask(rows=(0, 120), cols=(100, 160))
    for hist, codes in pixel_histogram_groups(rgb, mask).values():
        assert hist.sum() == pytest.approx(1.0) and np.all(codes[mask] >= 0)


def test_same_input_gives_identical_output():
    rgb, mask = textured_image(3), box_mask()
    first, second = pixel_histogram_groups(rgb, mask), pixel_histogram_groups(rgb.copy(), mask.copy())
    for name in PIXEL_GROUPS:
        np.testing.assert_array_equal(first[name][0], second[name][0])
        np.testing.assert_array_equal(first[name][1], second[name][1])


@pytest.mark.parametrize("rgb, mask", [
    (np.zeros((120, 160, 3), dtype=np.float32), box_mask()),
    (np.zeros((120, 160), dtype=np.uint8), box_mask()),
    (np.zeros((120, 160, 3), dtype=np.uint8), box_mask(100, 160)),
])
def test_bad_input_is_rejected(rgb, mask):
    with pytest.raises(ValueError):
        pixel_histogram_groups(rgb, mask)
