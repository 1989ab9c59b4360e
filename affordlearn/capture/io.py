"""Reading colour and depth images with checks that name the file and the reason.

OpenCV decodes a truncated JPEG or PNG without complaint (it fills the missing rows), so
completeness is checked on the bytes first: a PNG must end with its IEND chunk and a JPEG with
its EOI marker.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from affordlearn.errors import AffordlearnError

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
JPEG_SOI = b"\xff\xd8"
JPEG_EOI = b"\xff\xd9"


def _check_image_bytes(path: Path, data: bytes) -> None:
    if len(data) == 0:
        raise AffordlearnError(f"{path}: empty file")
    if data.startswith(PNG_SIGNATURE):
        if b"IEND" not in data[-16:]:
            raise AffordlearnError(f"{path}: truncated PNG (no IEND chunk at the end)")
    elif data.startswith(JPEG_SOI):
        if JPEG_EOI not in data.rstrip(b"\x00")[-4:]:
            raise AffordlearnError(f"{path}: truncated JPEG (no end-of-image marker)")
    else:
        raise AffordlearnError(f"{path}: not a PNG or JPEG image")


def _decode(path: Path, flags: int) -> np.ndarray:
    path = Path(path)
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise AffordlearnError(f"{path}: file not found") from None
    except OSError as err:
        raise AffordlearnError(f"{path}: cannot read ({err.strerror})") from None
    _check_image_bytes(path, data)
    image = cv2.imdecode(np.frombuffer(data, dtype=np.uint8), flags)
    if image is None:
        raise AffordlearnError(f"{path}: cannot decode image")
    return image


def read_rgb(path: str | Path) -> np.ndarray:
    """Colour image as uint8 H x W x 3 in RGB order."""
    image = _decode(Path(path), cv2.IMREAD_COLOR)
    if image.dtype != np.uint8:
        raise AffordlearnError(f"{path}: colour image is {image.dtype}, expected 8-bit")
    return cv2.cvtColor(image, cv2.COLOR_BGR2RGB)


def read_depth(path: str | Path) -> np.ndarray:
    """Depth image as uint16 H x W (depth_scale units per metre; 0 = missing)."""
    image = _decode(Path(path), cv2.IMREAD_UNCHANGED)
    if image.ndim != 2:
        raise AffordlearnError(f"{path}: depth image has {image.shape[2]} channels, expected 1")
    if image.dtype != np.uint16:
        bits = image.dtype.itemsize * 8
        raise AffordlearnError(f"{path}: depth image is {bits}-bit, expected 16-bit")
    return image


def write_png(path: str | Path, image: np.ndarray) -> None:
    """Write a PNG (RGB colour is converted to OpenCV's BGR); deterministic bytes."""
    path = Path(path)
    if image.ndim == 3 and image.shape[2] == 3:
        image = cv2.cvtColor(image, cv2.COLOR_RGB2BGR)
    if not cv2.imwrite(str(path), image):
        raise AffordlearnError(f"{path}: cannot write PNG")
