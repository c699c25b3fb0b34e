"""Frame encoding: arrays in, PNG or JPEG bytes out, and back.

Arrays are ``(H, W, 3)`` uint8 RGB or ``(H, W)`` uint8 grey, rows top to
bottom. PNG is lossless (used for STS frames, whose markers matter); JPEG is
allowed for the wrist camera.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import cv2
import numpy as np

from backend.store.errors import InvalidValue

ImageFormat = Literal["png", "jpeg"]
MEDIA_TYPES: dict[str, str] = {"png": "image/png", "jpeg": "image/jpeg"}
EXTENSIONS: dict[str, str] = {"png": ".png", "jpeg": ".jpg"}
_IMREAD_RGB: int | None = getattr(cv2, "IMREAD_COLOR_RGB", None)


@dataclass(frozen=True)
class Encoded:
    """One encoded frame: ``data`` bytes in ``format``, of an ``(height, width, channels)`` array."""

    format: ImageFormat
    data: bytes
    height: int
    width: int
    channels: int


def check_image(field: str, image: object) -> np.ndarray:
    """Return ``image`` as a C-contiguous uint8 array, or raise InvalidValue."""
    if not isinstance(image, np.ndarray):
        raise InvalidValue(field, f"expected a numpy uint8 array, got {type(image).__name__}")
    if image.dtype != np.uint8:
        raise InvalidValue(field, f"dtype is {image.dtype}; expected uint8")
    if (image.ndim == 3 and image.shape[2] == 3) or image.ndim == 2:
        if image.shape[0] < 1 or image.shape[1] < 1:
            raise InvalidValue(field, f"shape {image.shape} is empty")
        return np.ascontiguousarray(image)
    raise InvalidValue(field, f"shape {image.shape}; expected (H, W, 3) RGB or (H, W) grey")


def encode(
    image: np.ndarray,
    fmt: ImageFormat,
    *,
    jpeg_quality: int = 90,
    png_compression: int = 1,
    png_min_saving: float = 0.2,
) -> Encoded:
    """Encode a checked uint8 image (see :func:`check_image`).

    png_min_saving: when deflate saves less than this fraction of the raw
    size (noisy frames), store the PNG uncompressed instead: a few per cent
    more bytes, but about 3x faster to decode and encode. 0 disables.
    """
    pixels = cv2.cvtColor(image, cv2.COLOR_RGB2BGR) if image.ndim == 3 else image
    if fmt == "png":
        data = _png(pixels, png_compression)
        if png_compression > 0 and len(data) > (1.0 - png_min_saving) * pixels.nbytes:
            data = _png(pixels, 0)
    elif fmt == "jpeg":
        ok, buf = cv2.imencode(".jpg", pixels, [cv2.IMWRITE_JPEG_QUALITY, jpeg_quality])
        if not ok:  # pragma: no cover - OpenCV refuses only broken input
            raise InvalidValue("image", f"OpenCV could not encode a {image.shape} array as JPEG")
        data = buf.tobytes()
    else:
        raise InvalidValue.choice("format", fmt, tuple(MEDIA_TYPES))
    channels = 1 if image.ndim == 2 else 3
    return Encoded(fmt, data, image.shape[0], image.shape[1], channels)


def _png(pixels: np.ndarray, level: int) -> bytes:
    # The SUB row filter (each byte minus its left neighbour's): on the twin's noisy
    # STS frames deflate then saves 32 % (51 KB a frame) instead of 20 % without a
    # filter (60 KB) or 0 % stored (75 KB); PAETH/AVG save 35 % but decode ~1.5-2x
    # slower than SUB. Measured with ``sts-studio bench codecs`` and the store bench;
    # lossy codecs all move the STS pipeline's F~ by more than 1 % (see that bench).
    params = [
        cv2.IMWRITE_PNG_COMPRESSION,
        level,
        cv2.IMWRITE_PNG_FILTER,
        cv2.IMWRITE_PNG_FILTER_SUB if level > 0 else cv2.IMWRITE_PNG_FILTER_NONE,
    ]
    ok, buf = cv2.imencode(".png", pixels, params)
    if not ok:  # pragma: no cover - OpenCV refuses only broken input
        raise InvalidValue("image", f"OpenCV could not encode a {pixels.shape} array as PNG")
    return buf.tobytes()


def decode(data: bytes, channels: int = 3) -> np.ndarray:
    """Decode PNG or JPEG bytes to ``(H, W, 3)`` RGB (or ``(H, W)`` when ``channels`` is 1)."""
    buf = np.frombuffer(data, dtype=np.uint8)
    if channels == 1:
        out = cv2.imdecode(buf, cv2.IMREAD_GRAYSCALE)
    elif _IMREAD_RGB is not None:  # OpenCV >= 4.10 decodes straight to RGB
        out = cv2.imdecode(buf, _IMREAD_RGB)
    else:
        out = cv2.imdecode(buf, cv2.IMREAD_COLOR)
        if out is not None:
            out = cv2.cvtColor(out, cv2.COLOR_BGR2RGB)
    if out is None:
        raise InvalidValue("image", "bytes are not a PNG or JPEG image")
    return out


def is_png(data: bytes) -> bool:
    return data[:8] == b"\x89PNG\r\n\x1a\n"
