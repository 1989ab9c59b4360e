"""Label-free statistics of a colour camera's frames, to compare a real camera with synth's.

Two numbers per frame say most of what separates synthetic frames from a Kinect's:

- **Noise** in grey levels, measured where the image is flat: the residual of the grey image
  after a Gaussian smoothing of ``SMOOTHING_SIGMA`` px, its robust spread (1.4826 x the median
  absolute deviation) over the flattest ``FLAT_SHARE`` of the pixels (lowest gradient at a
  coarser scale), divided by the residual's gain on white noise, so that white noise of
  standard deviation s measures s. A camera that smooths its noise (demosaicing, compression)
  measures less than its noise's standard deviation: the number compares frames, it is not the
  sensor's noise.
- **Mean grey**: the frame's mean 8-bit Rec. 601 luma, what an auto exposure meters.

``synth.colour.noise`` and ``synth.view.mean_grey`` are the knobs that move them.
"""

from __future__ import annotations

import cv2
import numpy as np

SMOOTHING_SIGMA = 2.0
GRADIENT_SIGMA = 3.0
FLAT_SHARE = 0.3


def _white_noise_gain(sigma: float) -> float:
    """Standard deviation of (delta - Gaussian) applied to unit white noise (OpenCV's sampled kernel)."""
    kernel_1d = cv2.getGaussianKernel(int(2 * np.ceil(4 * sigma) + 1), sigma)[:, 0]
    kernel = np.outer(kernel_1d, kernel_1d)
    residual = -kernel
    residual[kernel.shape[0] // 2, kernel.shape[1] // 2] += 1.0
    return float(np.sqrt(np.sum(residual**2)))


_GAIN = _white_noise_gain(SMOOTHING_SIGMA)


def grey(rgb: np.ndarray) -> np.ndarray:
    """Rec. 601 luma (float32, 0-255) of a uint8 RGB image."""
    rgb = np.asarray(rgb)
    if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
        raise ValueError(f"expected a uint8 H x W x 3 RGB image, got {rgb.dtype} {rgb.shape}")
    return cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY).astype(np.float32)


def flat_region_noise(gray: np.ndarray) -> float:
    """Noise of a grey image (0-255) in grey levels, over its flattest pixels (module docstring)."""
    gray = np.asarray(gray, np.float32)
    size = int(2 * np.ceil(4 * SMOOTHING_SIGMA) + 1)
    residual = gray - cv2.GaussianBlur(gray, (size, size), SMOOTHING_SIGMA, borderType=cv2.BORDER_REFLECT_101)
    smooth = cv2.GaussianBlur(gray, (0, 0), GRADIENT_SIGMA)
    gradient = np.hypot(cv2.Sobel(smooth, cv2.CV_32F, 1, 0), cv2.Sobel(smooth, cv2.CV_32F, 0, 1))
    # the border is where smoothing reflects the image: leave it out
    inner = np.zeros(gray.shape, bool)
    margin = size
    inner[margin:-margin, margin:-margin] = True
    flat = inner & (gradient <= np.quantile(gradient[inner], FLAT_SHARE))
    values = residual[flat]
    return float(1.4826 * np.median(np.abs(values - np.median(values))) / _GAIN)


def frame_statistics(rgb: np.ndarray) -> dict[str, float]:
    """``noise`` (grey levels, flat regions), ``mean_grey`` (0-255) and ``clipped`` (share of pixels
    with a channel at 255) of one uint8 RGB frame."""
    g = grey(rgb)
    return {"noise": flat_region_noise(g), "mean_grey": float(g.mean()),
            "clipped": float(np.mean(np.asarray(rgb).max(axis=2) >= 255))}
