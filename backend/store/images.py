"""Frame encoding: arrays in, bytes out, and back.

Arrays are ``(H, W, 3)`` uint8 RGB or ``(H, W)`` uint8 grey, rows top to
bottom. Three formats:

- ``zstd`` (lossless, the STS frames' default): the studio's own layout, below.
- ``png`` (lossless; what stores before schema 5 hold, and an option).
- ``jpeg`` (lossy; the wrist camera's default).

Why a format of our own for the STS frames: they carry a camera's noise (the twin's
about 1.5 grey levels per pixel), which no lossless coder removes, so PNG saves only
about 40 % of the raw size and spends most of a read inflating. Measured on this 2-core
machine, per frame (PNG as the store wrote it: SUB filter, deflate 1):

- twin demo and replay, 147 frames: PNG 45.7 KB decoded in 0.50 ms; zstd 43.1 KB, 0.16 ms;
- twin calibration run, 155 frames: PNG 46.4 KB, 0.59 ms; zstd 43.7 KB, 0.13 ms;
- ``bench store``'s synthetic frames, 120: PNG 50.6 KB, 0.54 ms; zstd 52.0 KB, 0.12 ms.

Encoding takes 0.9-1.1 ms against PNG's 1.1-1.3. Level 5 is the lowest zstd level that
reaches this size: level 1 gives 46.1 KB on the twin's frames (in 0.4 ms), level 6 the
same 43.1 KB as level 5 but in 1.7 ms. Of the row filters whose inverse is a few whole-array
operations, "up" decodes fastest; "a + b - c" (the gradient) gives 40 KB but takes 0.1
ms longer to undo. Lossy codecs move the STS pipeline's F~ by more than the 1 % its
frames must keep (``sts-studio bench codecs``).

The ``zstd`` layout: a 12-byte header (``STSZ``, layout version 1, the row filter, 1
or 3 channels, a zero byte, height and width as little-endian uint16), then one zstd
frame of the filtered pixels. Filter 1 ("up") stores each row minus the row above,
byte by byte modulo 256; the first row as it is.
"""

from __future__ import annotations

import struct
import threading
from dataclasses import dataclass
from typing import Literal

import cv2
import numpy as np
import zstandard

from backend.store.errors import InvalidValue

ImageFormat = Literal["png", "jpeg", "zstd"]
FORMATS: tuple[str, ...] = ("zstd", "png", "jpeg")
LOSSLESS: tuple[str, ...] = ("zstd", "png")
MEDIA_TYPES: dict[str, str] = {
    "png": "image/png",
    "jpeg": "image/jpeg",
    "zstd": "application/x-sts-frame+zstd",
}
EXTENSIONS: dict[str, str] = {"png": ".png", "jpeg": ".jpg", "zstd": ".stsz"}
#: formats a browser or an image viewer shows as they are
VIEWABLE: tuple[str, ...] = ("png", "jpeg")
ZSTD_MAGIC = b"STSZ"
_ZSTD_HEADER = struct.Struct("<4sBBBBHH")
_ZSTD_VERSION = 1
_FILTER_UP = 1
ZSTD_LEVEL = 5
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
    """Encode a checked uint8 image (see :func:`check_image`) as ``fmt``.

    png_min_saving: when deflate saves less than this fraction of the raw
    size (noisy frames), store the PNG uncompressed instead: a few per cent
    more bytes, but about 3x faster to decode and encode. 0 disables.
    """
    channels = 1 if image.ndim == 2 else 3
    if fmt == "zstd":
        return Encoded(fmt, encode_zstd(image), image.shape[0], image.shape[1], channels)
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
        raise InvalidValue.choice("format", fmt, FORMATS)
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


_codecs = threading.local()  # zstd contexts are not to be shared between threads


def _zstd() -> tuple[zstandard.ZstdCompressor, zstandard.ZstdDecompressor]:
    pair = getattr(_codecs, "pair", None)
    if pair is None:
        pair = _codecs.pair = (
            zstandard.ZstdCompressor(level=ZSTD_LEVEL),
            zstandard.ZstdDecompressor(),
        )
    return pair


def encode_zstd(image: np.ndarray) -> bytes:
    """The ``zstd`` layout (module docstring) of a checked uint8 image."""
    h, w = image.shape[:2]
    if h > 0xFFFF or w > 0xFFFF:
        raise InvalidValue("image", f"{w}x{h} is larger than 65535 px a side")
    rows = image.reshape(h, -1)
    filtered = np.empty_like(rows)
    filtered[0] = rows[0]
    np.subtract(rows[1:], rows[:-1], out=filtered[1:])  # uint8: modulo 256
    channels = 1 if image.ndim == 2 else 3
    header = _ZSTD_HEADER.pack(ZSTD_MAGIC, _ZSTD_VERSION, _FILTER_UP, channels, 0, h, w)
    return header + _zstd()[0].compress(filtered.data)


def _decode_zstd(data: bytes) -> np.ndarray:
    if len(data) < _ZSTD_HEADER.size:
        raise InvalidValue("image", "bytes are too short for an STS zstd frame")
    _magic, version, filt, channels, _, h, w = _ZSTD_HEADER.unpack_from(data)
    if version != _ZSTD_VERSION or filt != _FILTER_UP or channels not in (1, 3):
        raise InvalidValue(
            "image",
            f"STS zstd frame of layout {version}, filter {filt}, {channels} channels: "
            f"this studio reads layout {_ZSTD_VERSION}, filter {_FILTER_UP}, 1 or 3 channels",
        )
    try:
        raw = _zstd()[1].decompress(memoryview(data)[_ZSTD_HEADER.size :], h * w * channels)
    except zstandard.ZstdError as exc:
        raise InvalidValue("image", f"STS zstd frame is corrupt: {exc}") from exc
    if len(raw) != h * w * channels:
        raise InvalidValue(
            "image", f"STS zstd frame holds {len(raw)} bytes, not {h}x{w}x{channels}"
        )
    a = np.frombuffer(raw, np.uint8).reshape(h, w * channels).copy()
    b = np.empty_like(a)
    # undo the "up" filter: a prefix sum down the rows (modulo 256), in log2(h) whole-array
    # steps (Hillis-Steele): 0.04 ms for 212 x 120 x 3, where numpy's cumsum takes 0.18
    k = 1
    while k < h:
        b[:k] = a[:k]
        np.add(a[k:], a[:-k], out=b[k:])
        a, b = b, a
        k *= 2
    return a.reshape(h, w, channels) if channels == 3 else a


def decode(data: bytes, channels: int = 3) -> np.ndarray:
    """Decode zstd, PNG or JPEG bytes to ``(H, W, 3)`` RGB (or ``(H, W)`` when
    ``channels`` is 1). A zstd frame names its own channels."""
    if data[:4] == ZSTD_MAGIC:
        return _decode_zstd(data)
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
        raise InvalidValue("image", "bytes are not an STS zstd frame, a PNG or a JPEG image")
    return out


def is_png(data: bytes) -> bool:
    return data[:8] == b"\x89PNG\r\n\x1a\n"
