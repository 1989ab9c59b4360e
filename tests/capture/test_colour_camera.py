import numpy as np
import pytest

from affordlearn.capture.colour_camera import flat_region_noise, frame_statistics, grey


def _noisy(shape, sigma, seed, edge=False):
    rng = np.random.default_rng(seed)
    image = np.full(shape, 110.0)
    if edge:  # a strong step edge and a ramp: not flat, so they must not count as noise
        image[:, shape[1] // 2:] = 190.0
        image[: shape[0] // 4] += np.linspace(0, 60, shape[1])[None, :]
    return image + rng.normal(0, sigma, shape)


@pytest.mark.parametrize("sigma", [0.7, 3.0])
def test_white_noise_measures_its_standard_deviation(sigma):
    assert flat_region_noise(_noisy((240, 320), sigma, 0)) == pytest.approx(sigma, rel=0.05)
    assert flat_region_noise(_noisy((240, 320), sigma, 1, edge=True)) == pytest.approx(sigma, rel=0.07)


def test_smoothed_noise_measures_less_and_a_flat_image_none():
    import cv2

    noisy = _noisy((240, 320), 3.0, 2).astype(np.float32)
    assert flat_region_noise(cv2.GaussianBlur(noisy, (0, 0), 1.0)) < 0.5 * flat_region_noise(noisy)
    assert flat_region_noise(np.full((100, 100), 50.0)) == 0.0


def test_frame_statistics_know_the_mean_grey_and_the_clipped_share():
    rgb = np.zeros((100, 200, 3), np.uint8)
    rgb[:, :100] = (255, 255, 255)
    rgb[:, 100:150] = (0, 255, 0)  # clipped in one channel
    stats = frame_statistics(rgb)
    assert stats["mean_grey"] == pytest.approx((255 * 100 + 0.587 * 255 * 50) / 200, abs=0.6)
    assert stats["clipped"] == pytest.approx(0.75)
    with pytest.raises(ValueError, match="uint8 H x W x 3"):
        grey(rgb.astype(np.float32))
