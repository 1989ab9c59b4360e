"""Point-based image groups: gradient-order and brightness histograms, colour quantisation.

The paper's "local" image features (section "Features"): "histograms of intensity and gradient
order 1, 2, 3", "the mapping of colors to a finite set of colors and computing the histogram over
the mapped colors" and "entropy, mean, and variance over the color quantized object", computed
only for the pixels of the object ("for the gradients, we only compute the gradients for pixels
associated with the point cloud"). Every pixel keeps the bin it fell in, so the feature
projection can colour it by that bin's learned weight.

Gradient orders
---------------
The grey image ``I`` (Rec. 601 luma, scaled to [0, 1]) is differentiated with Gaussian derivative
filters of scale ``GRADIENT_SIGMA`` pixels (smoothing keeps third derivatives of an 8-bit JPEG
from being pure noise). The magnitude of order ``k`` is the Frobenius norm of the tensor of all
``k``-th partial derivatives, which is invariant to image rotation:

- order 1: ``sqrt(Ix^2 + Iy^2)``
- order 2: ``sqrt(Ixx^2 + 2 Ixy^2 + Iyy^2)``
- order 3: ``sqrt(Ixxx^2 + 3 Ixxy^2 + 3 Ixyy^2 + Iyyy^2)``

in units of intensity per pixel^k (the kernels are normalised so that they are exact on
polynomials: ``x^k / k!`` has ``k``-th derivative 1).

Bin edges (fixed, so histograms compare across captures)
--------------------------------------------------------
- Gradient order ``k``: ten edges spaced geometrically from ``p_k / 255`` to ``p_k / 2``, where
  ``p_k`` is the peak order-``k`` response to a full-contrast (0 to 1) straight step edge. The
  lowest bin thus holds responses below that of a one-grey-level step (flat regions, a constant
  image), the highest bin edges of at least half full contrast; geometric spacing because
  gradient magnitudes are heavy-tailed (mostly small, a few strong edges).
- Brightness: eleven equal bins over the 8-bit grey range [0, 256).

Colour chart (fixed, 32 entries, CIELab with D65 white)
-------------------------------------------------------
- Indices 0-7: the achromatic axis, ``a* = b* = 0`` at 8 equally spaced ``L*`` = 5, 17.9, ..., 95,
  black to white; greys, shading and specular highlights get their own entries.
- Indices 8-31: 8 hues at ``h`` = 0, 45, ..., 315 degrees (from the +a* axis towards +b*: red,
  orange, yellow, yellow-green, green, cyan, blue, purple), each at ``L*`` = 30, 55, 80 with chroma
  ``C*`` = 35, ordered hue-major then lightness. Index ``8 + 3 * hue + level``.

A pixel maps to the entry nearest in CIELab (Euclidean, the CIE76 colour difference). The chart's
order (greys by lightness, then colours by hue) gives the mean and spread of the indices in
``color_stats`` a coarse meaning (dark-to-light greys, then hue).
"""

from __future__ import annotations

import cv2
import numpy as np

N_GRADIENT_BINS = 11
N_BRIGHTNESS_BINS = 11
N_COLORS = 32
GRADIENT_SIGMA = 1.0
PIXEL_GROUPS = ("intensity_grad1", "intensity_grad2", "intensity_grad3", "brightness", "color_quantization")


def _gaussian_derivative_kernels(sigma: float) -> list[np.ndarray]:
    """Correlation kernels (orders 0-3) that are exact on polynomials up to their order.

    Order ``k`` gives the ``k``-th derivative of the Gaussian-smoothed signal; applied to
    ``x^k / k!`` it returns 1, and it returns 0 on every polynomial of lower degree.
    """
    radius = int(np.ceil(4.0 * sigma)) + 1
    x = np.arange(-radius, radius + 1, dtype=np.float64)
    g = np.exp(-0.5 * (x / sigma) ** 2)
    g /= g.sum()
    # Correlation with k0(s) = (-1)^k g^(k)(s) is convolution with g^(k) (odd orders flip sign).
    k1 = x / sigma**2 * g
    k2 = (x**2 / sigma**4 - 1.0 / sigma**2) * g
    k3 = (x**3 / sigma**6 - 3.0 * x / sigma**4) * g
    # Sampling a Gaussian breaks the continuous moment identities slightly: remove the
    # responses to lower-degree polynomials explicitly, then normalise the leading moment.
    k2 -= k2.sum() * g
    k3 -= (k3 @ x) / (k1 @ x) * k1
    k1 /= k1 @ x
    k2 /= k2 @ (x**2 / 2.0)
    k3 /= k3 @ (x**3 / 6.0)
    return [g, k1, k2, k3]


_KERNELS = _gaussian_derivative_kernels(GRADIENT_SIGMA)
_KERNEL_RADIUS = (len(_KERNELS[0]) - 1) // 2


def _step_edge_peaks() -> np.ndarray:
    """Peak |order-k response| (k = 1, 2, 3) to a straight 0-to-1 step edge."""
    step = (np.arange(-4 * _KERNEL_RADIUS, 4 * _KERNEL_RADIUS) >= 0).astype(np.float64)
    return np.array([np.abs(np.correlate(step, _KERNELS[k], mode="valid")).max() for k in (1, 2, 3)])


STEP_EDGE_PEAKS = _step_edge_peaks()
#: Interior bin edges (10 per order) for gradient orders 1, 2, 3; see the module docstring.
GRADIENT_BIN_EDGES = tuple(np.geomspace(p / 255.0, p / 2.0, N_GRADIENT_BINS - 1) for p in STEP_EDGE_PEAKS)
#: Interior brightness bin edges on the 8-bit grey scale.
BRIGHTNESS_BIN_EDGES = np.arange(1, N_BRIGHTNESS_BINS) * (256.0 / N_BRIGHTNESS_BINS)


def _color_chart_lab() -> np.ndarray:
    """The fixed 32-entry CIELab chart (32 x 3: L*, a*, b*); see the module docstring."""
    greys = np.column_stack([np.linspace(5.0, 95.0, 8), np.zeros(8), np.zeros(8)])
    colours = []
    for hue_deg in np.arange(8) * 45.0:
        h = np.deg2rad(hue_deg)
        for lightness in (30.0, 55.0, 80.0):
            colours.append((lightness, 35.0 * np.cos(h), 35.0 * np.sin(h)))
    return np.vstack([greys, np.array(colours)])


COLOR_CHART_LAB = _color_chart_lab()


def rgb_to_lab(rgb_pixels: np.ndarray) -> np.ndarray:
    """CIELab (D65; L* in [0, 100]) of uint8 sRGB pixels of any shape (..., 3), as float64."""
    rgb_pixels = np.asarray(rgb_pixels, dtype=np.uint8)
    flat = rgb_pixels.reshape(-1, 1, 3).astype(np.float32) / 255.0
    # OpenCV's float conversion linearises sRGB and uses the D65 white point: true CIELab.
    lab = cv2.cvtColor(flat, cv2.COLOR_RGB2Lab)
    return lab.reshape(rgb_pixels.shape).astype(np.float64)


def quantize_colors(rgb_pixels: np.ndarray) -> np.ndarray:
    """Index (int16) of the nearest chart entry in CIELab for each pixel of (..., 3) uint8 RGB."""
    rgb_pixels = np.asarray(rgb_pixels, dtype=np.uint8)
    lab = rgb_to_lab(rgb_pixels).reshape(-1, 3)
    # ||a - c||^2 = ||a||^2 - 2 a.c + ||c||^2; ||a||^2 does not change the argmin.
    d2 = -2.0 * lab @ COLOR_CHART_LAB.T + np.einsum("ij,ij->i", COLOR_CHART_LAB, COLOR_CHART_LAB)
    return np.argmin(d2, axis=1).astype(np.int16).reshape(rgb_pixels.shape[:-1])


def gradient_magnitudes(gray: np.ndarray) -> list[np.ndarray]:
    """Rotation-invariant gradient magnitudes of orders 1, 2, 3 of a float grey image.

    Parameters
    ----------
    gray : ndarray (H, W)
        Intensity in [0, 1].

    Returns
    -------
    list of three float32 (H, W) arrays; borders are handled by reflection.
    """
    gray = np.asarray(gray, dtype=np.float32)
    kernels = [k.astype(np.float32) for k in _KERNELS]

    def partial(order_x: int, order_y: int) -> np.ndarray:
        return cv2.sepFilter2D(gray, cv2.CV_32F, kernels[order_x], kernels[order_y],
                               borderType=cv2.BORDER_REFLECT_101)

    ix, iy = partial(1, 0), partial(0, 1)
    ixx, ixy, iyy = partial(2, 0), partial(1, 1), partial(0, 2)
    ixxx, ixxy, ixyy, iyyy = partial(3, 0), partial(2, 1), partial(1, 2), partial(0, 3)
    # Frobenius norms of the symmetric derivative tensors (binomial multiplicities).
    m1 = np.sqrt(ix**2 + iy**2)
    m2 = np.sqrt(ixx**2 + 2.0 * ixy**2 + iyy**2)
    m3 = np.sqrt(ixxx**2 + 3.0 * ixxy**2 + 3.0 * ixyy**2 + iyyy**2)
    return [m1, m2, m3]


def checked_image_and_mask(rgb, mask) -> tuple[np.ndarray, np.ndarray]:
    """``rgb`` as a uint8 H x W x 3 array and ``mask`` as a bool image of its size, or ValueError."""
    rgb = np.asarray(rgb)
    mask = np.asarray(mask, dtype=bool)
    if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
        raise ValueError(f"expected a uint8 H x W x 3 RGB image, got {rgb.dtype} {rgb.shape}")
    if mask.shape != rgb.shape[:2]:
        raise ValueError(f"image is {rgb.shape[:2]} but mask is {mask.shape}")
    return rgb, mask


def _normalised_histogram(codes: np.ndarray, n_bins: int) -> np.ndarray:
    hist = np.bincount(codes.astype(np.int64), minlength=n_bins).astype(np.float64)
    total = hist.sum()
    return hist / total if total > 0 else hist


def pixel_histogram_groups(rgb: np.ndarray, mask: np.ndarray) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Histograms over the object's pixels, and the bin of every pixel, for the point-based groups.

    Parameters
    ----------
    rgb : ndarray of uint8 (H, W, 3)
        Colour image in RGB order.
    mask : ndarray of bool (H, W)
        The object's pixels. Derivatives are taken on the image around the object (so a pixel's
        value does not depend on where the mask ends); only masked pixels are counted.

    Returns
    -------
    dict
        ``{name: (hist, codes)}`` for ``intensity_grad1``, ``intensity_grad2``,
        ``intensity_grad3``, ``brightness`` (11 bins each) and ``color_quantization`` (32 bins).
        ``hist`` is float64 summing to 1 (all zeros when the mask is empty); ``codes`` is int16
        (H, W): the bin of each masked pixel, -1 elsewhere.
    """
    rgb, mask = checked_image_and_mask(rgb, mask)
    height, width = mask.shape
    codes = {name: np.full((height, width), -1, dtype=np.int16) for name in PIXEL_GROUPS}
    out_bins = {name: N_COLORS if name == "color_quantization" else N_GRADIENT_BINS for name in PIXEL_GROUPS}
    if not mask.any():
        return {name: (np.zeros(out_bins[name]), codes[name]) for name in PIXEL_GROUPS}

    # Work on the mask's bounding box plus the filter support: same values as on the full
    # image away from the image border, at a fraction of the cost.
    rows = np.flatnonzero(mask.any(axis=1))
    cols = np.flatnonzero(mask.any(axis=0))
    margin = 2 * _KERNEL_RADIUS
    r0, r1 = max(0, rows[0] - margin), min(height, rows[-1] + 1 + margin)
    c0, c1 = max(0, cols[0] - margin), min(width, cols[-1] + 1 + margin)
    rgb_box, mask_box = rgb[r0:r1, c0:c1], mask[r0:r1, c0:c1]
    gray_u8 = cv2.cvtColor(np.ascontiguousarray(rgb_box), cv2.COLOR_RGB2GRAY)

    magnitudes = gradient_magnitudes(gray_u8.astype(np.float32) / 255.0)
    values = {f"intensity_grad{k + 1}": (magnitudes[k][mask_box], GRADIENT_BIN_EDGES[k]) for k in range(3)}
    values["brightness"] = (gray_u8[mask_box].astype(np.float64), BRIGHTNESS_BIN_EDGES)

    result = {}
    for name, (vals, edges) in values.items():
        # side="right": a value equal to an edge belongs to the bin above it.
        pixel_codes = np.searchsorted(edges, vals, side="right").astype(np.int16)
        codes[name][r0:r1, c0:c1][mask_box] = pixel_codes
        result[name] = (_normalised_histogram(pixel_codes, N_GRADIENT_BINS), codes[name])
    color_codes = quantize_colors(rgb_box[mask_box])
    codes["color_quantization"][r0:r1, c0:c1][mask_box] = color_codes
    result["color_quantization"] = (_normalised_histogram(color_codes, N_COLORS), codes["color_quantization"])
    return {name: result[name] for name in PIXEL_GROUPS}


def color_stats(color_codes: np.ndarray) -> np.ndarray:
    """Entropy (nats), mean and standard deviation of quantised colour indices.

    Parameters
    ----------
    color_codes : ndarray of int
        Chart indices of the object's pixels; negative entries (no pixel) are ignored.

    Returns
    -------
    ndarray of float64 (3,): ``[entropy, mean, std]``; zeros when there is no valid index.
    """
    codes = np.asarray(color_codes).ravel()
    codes = codes[codes >= 0].astype(np.int64)
    if len(codes) == 0:
        return np.zeros(3)
    p = np.bincount(codes, minlength=N_COLORS) / len(codes)
    p = p[p > 0]
    entropy = float(-(p * np.log(p)).sum())
    return np.array([max(entropy, 0.0), codes.mean(), codes.std()], dtype=np.float64)
