"""Rendering point splats through the camera onto the colour image."""

import numpy as np
import pytest

from affordlearn.analysis.render import (
    auto_splat_radius,
    blue_red,
    crop_box,
    dim_image,
    project_to_image,
    render_importance,
    splat,
)

K = {"fx": 100.0, "fy": 100.0, "cx": 50.0, "cy": 40.0, "width": 100, "height": 80}


def test_blue_red_endpoints():
    np.testing.assert_array_equal(blue_red(np.array([0.0, 1.0, 0.5, 2.0])), [[0, 0, 255], [255, 0, 0], [128, 0, 128], [255, 0, 0]])


def test_projection_round_trips_a_back_projected_pixel():
    row, col, z = 10.0, 70.0, 0.9
    xyz = np.array([[(col - K["cx"]) * z / K["fx"], (row - K["cy"]) * z / K["fy"], z]])
    r, c = project_to_image(xyz, K, (80, 100))
    assert (r[0], c[0]) == pytest.approx((row, col))
    r2, c2 = project_to_image(xyz, K, (160, 200))  # colour image at twice the depth resolution
    assert (r2[0], c2[0]) == pytest.approx((2 * row, 2 * col))


def test_splat_nearest_point_wins():
    image = np.zeros((10, 10, 3), np.uint8)
    colours = np.array([[255, 0, 0], [0, 0, 255]], np.uint8)
    out = splat(image, np.array([5.0, 5.0]), np.array([5.0, 6.0]), np.array([2.0, 1.0]), colours, radius=1)
    assert tuple(out[5, 6]) == (0, 0, 255)  # the nearer (blue) point covers the shared pixel
    assert tuple(out[5, 5]) == (0, 0, 255)
    assert tuple(out[5, 4]) == (255, 0, 0)
    assert tuple(out[0, 0]) == (0, 0, 0)
    assert image.sum() == 0  # input untouched
    # points outside the image or behind the camera are ignored
    out = splat(image, np.array([-5.0, 3.0]), np.array([3.0, 3.0]), np.array([1.0, -1.0]), colours, radius=1)
    assert out.sum() == 0


def test_auto_radius_follows_point_spacing():
    rows, cols = np.mgrid[0:40:4, 0:40:4]
    assert auto_splat_radius(rows.ravel().astype(float), cols.ravel().astype(float)) == 3
    assert auto_splat_radius(np.array([1.0]), np.array([1.0])) == 1


def test_dim_and_crop():
    assert dim_image(np.full((2, 2, 3), 200, np.uint8)).max() == 90
    r0, r1, c0, c1 = crop_box(np.array([20.0, 40.0]), np.array([30.0, 50.0]), (80, 100), margin=0.25, min_size=10)
    assert r0 <= 20 and r1 >= 40 and c0 <= 30 and c1 >= 50
    assert (r1 - r0) == pytest.approx(30, abs=2)
    # an elongated object: the same padding on both axes, no square full of background
    r0, r1, c0, c1 = crop_box(np.array([40.0, 44.0]), np.array([10.0, 90.0]), (80, 100), margin=0.1, min_size=4)
    assert (c1 - c0) == pytest.approx(96, abs=2) and (r1 - r0) == pytest.approx(20, abs=2)
    assert crop_box(np.array([np.nan]), np.array([np.nan]), (80, 100)) == (0, 80, 0, 100)
    r0, r1, c0, c1 = crop_box(np.array([1.0, 2.0]), np.array([1.0, 2.0]), (80, 100), min_size=64)
    assert (r0, c0) == (0, 0) and r1 > r0 and c1 > c0  # clipped at the border


def test_render_importance_colours_the_object():
    rows, cols = np.mgrid[20:60:2, 30:70:2]
    rows, cols = rows.ravel().astype(float), cols.ravel().astype(float)
    z = np.full(rows.size, 0.8)
    xyz = np.column_stack([(cols - K["cx"]) * z / K["fx"], (rows - K["cy"]) * z / K["fy"], z])
    importance = (rows < 40).astype(float)  # top half red, bottom half blue
    rgb = np.full((80, 100, 3), 200, np.uint8)
    full = render_importance(rgb, xyz, importance, K, crop=False)
    assert tuple(full[30, 50]) == (255, 0, 0)
    assert tuple(full[50, 50]) == (0, 0, 255)
    assert tuple(full[5, 5]) == tuple(dim_image(rgb)[5, 5])
    cropped = render_importance(rgb, xyz, importance, K)
    assert cropped.shape[0] < 80 and cropped.shape[1] < 100
    with pytest.raises(ValueError):
        render_importance(rgb[..., 0], xyz, importance, K)
    with pytest.raises(ValueError):
        render_importance(rgb, xyz, importance[:-1], K)


def test_small_objects_are_rendered_larger_in_place():
    rows, cols = np.mgrid[20:40:2, 30:50:2]
    rows, cols = rows.ravel().astype(float), cols.ravel().astype(float)
    z = np.full(rows.size, 0.8)
    xyz = np.column_stack([(cols - K["cx"]) * z / K["fx"], (rows - K["cy"]) * z / K["fy"], z])
    importance = (rows < 30).astype(float)
    rgb = np.full((80, 100, 3), 200, np.uint8)
    small = render_importance(rgb, xyz, importance, K, margin=0.1)
    big = render_importance(rgb, xyz, importance, K, margin=0.1, min_side_px=200)
    assert max(big.shape[:2]) >= 199 and big.shape[0] / big.shape[1] == pytest.approx(small.shape[0] / small.shape[1], rel=0.05)
    h = big.shape[0]
    assert tuple(big[int(0.42 * h), big.shape[1] // 2]) == (255, 0, 0)  # upper half red (object in the middle 28%)
    assert tuple(big[int(0.58 * h), big.shape[1] // 2]) == (0, 0, 255)  # lower half blue
