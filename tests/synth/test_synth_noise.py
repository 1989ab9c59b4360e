"""Kinect-v1 noise: the axial model on flat planes, quantisation, dropout on glass."""

from dataclasses import replace

import numpy as np
import pytest

from affordlearn.synth import catalogue as C
from affordlearn.synth.noise import (
    KinectParams, axial_sigma, fraction_mask, lateral_sigma_px, quantise_disparity, shift_image, to_millimetres,
)
from affordlearn.synth.render import PinholeCamera, look_at, render, sample_view

INTR = PinholeCamera(640, 480, 570.3, 570.3, 319.5, 239.5)


def test_axial_model_known_values():
    # Nguyen et al. 2012: 1.2 mm at 0.4 m, + 1.9 mm at 1.4 m, angle term only at grazing angles.
    assert axial_sigma(0.4, 0.0) == pytest.approx(0.0012)
    assert axial_sigma(1.4, 0.0) == pytest.approx(0.0031)
    assert axial_sigma(1.0, np.deg2rad(10)) - axial_sigma(1.0, 0.0) < 2e-6
    assert axial_sigma(1.0, np.deg2rad(80)) > 2 * axial_sigma(1.0, 0.0)
    assert lateral_sigma_px(0.0) == pytest.approx(0.8)


def test_disparity_steps_are_one_eighth_pixel():
    p = KinectParams()
    z = np.linspace(0.5, 1.5, 2000)
    q = np.unique(quantise_disparity(z, p))
    d = p.baseline_m * p.disparity_focal_px / q
    np.testing.assert_allclose(np.diff(np.sort(d)), 1 / 8, atol=1e-6)
    # Depth steps grow with z^2: ~1.3 mm at 0.6 m, ~5.6 mm at 1.4 m.
    step = lambda z: z**2 / (p.baseline_m * p.disparity_focal_px * 8)
    assert np.max(np.abs(quantise_disparity(z, p) - z)) <= step(1.5) / 2 + 1e-9


def test_fraction_mask_hits_the_fraction_in_patches():
    rng = np.random.default_rng(0)
    field = rng.random((100, 100))
    region = np.zeros((100, 100), bool)
    region[20:80, 10:90] = True
    m = fraction_mask(field, region, 0.7)
    assert not m[~region].any()
    assert m[region].mean() == pytest.approx(0.7, abs=0.01)


def test_shift_image_and_millimetres():
    img = np.arange(12).reshape(3, 4)
    s = shift_image(img, 1, 1)
    assert s[1, 1] == img[0, 0] and (s[0] == 0).all() and (s[:, 0] == 0).all()
    mm = to_millimetres(np.array([0.0, 0.6004, 70.0]))
    assert mm.dtype == np.uint16 and mm.tolist() == [0, 600, 65535]


def plane_view(height: float):
    inst = C.sample_instance("Ball", np.random.default_rng(0))
    view = sample_view(inst, np.random.default_rng(1))
    cam = np.array([0.0, 0.0, height])
    return replace(view, camera_position=cam.tolist(), camera_rotation=look_at(cam, np.zeros(3)).tolist(),
                   table_size=[4.0, 4.0], table_centre=[0.0, 0.0], surface="laminate", misregistration=[0, 0])


@pytest.mark.parametrize("z", [0.6, 1.0, 1.4])
def test_flat_plane_noise_matches_the_axial_model(z):
    out = render(None, plane_view(z), INTR, KinectParams())
    d = out["depth"][40:440, 60:580]
    valid = d > 0
    assert valid.mean() > 0.98  # a fronto-parallel plane in range is almost fully measured
    assert np.median(d[valid]) == pytest.approx(z, abs=0.003)
    residual = d[valid] - z
    std = residual.std()
    model = axial_sigma(z, 0.0)
    assert abs(std - model) / model < 0.3, (z, std, model)


def glass_cup():
    rng = np.random.default_rng(2)
    inst = C.sample_instance("Glass", rng, material="glass")
    view = sample_view(inst, rng)
    return inst, view


def test_glass_loses_most_of_its_depth():
    inst, view = glass_cup()
    out = render(C.build_parts(inst), view, INTR, KinectParams())
    mask = out["mask"]
    assert mask.sum() > 500
    assert (out["depth"][mask] == 0).mean() >= 0.6


def test_the_same_object_in_plastic_keeps_its_depth():
    inst, view = glass_cup()
    plastic = replace(inst, material="plastic")
    out = render(C.build_parts(plastic), view, INTR, KinectParams())
    mask = out["mask"]
    assert (out["depth"][mask] == 0).mean() < 0.25
