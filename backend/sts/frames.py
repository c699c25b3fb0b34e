"""Reading STS recordings: a video file, a folder of images, or one image.

Frames come out as OpenCV reads them, (H, W, 3) uint8 BGR; the pipeline uses
only the green channel, which is the same in RGB and BGR.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path

import cv2
import numpy as np

from backend.sts.errors import StsError

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp")
VALID_SOURCES = (
    "a video file OpenCV can decode (e.g. .avi with FFV1 or MJPG, .mp4, .mkv), "
    f"a folder of images ({', '.join(IMAGE_SUFFIXES)}, read in name order), or one image"
)


class RecordingError(StsError):
    """A recording, reference image or homography file that cannot be read."""


def read_image(path: Path) -> np.ndarray:
    """(H, W, 3) uint8 BGR image; RecordingError if it cannot be read."""
    img = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if img is None:
        raise RecordingError(
            f"cannot read image {path}; valid: an image file ({', '.join(IMAGE_SUFFIXES)})"
        )
    return img


def image_files(folder: Path) -> list[Path]:
    """Image files directly in ``folder``, sorted by name."""
    return sorted(p for p in folder.iterdir() if p.is_file() and p.suffix.lower() in IMAGE_SUFFIXES)


def iter_frames(path: Path) -> Iterator[tuple[str, np.ndarray]]:
    """Yield (name, frame) pairs of a recording; RecordingError if none can be read."""
    path = Path(path)
    if not path.exists():
        raise RecordingError(f"{path} does not exist; valid: {VALID_SOURCES}")
    if path.is_dir():
        files = image_files(path)
        if not files:
            raise RecordingError(f"folder {path} holds no images; valid: {VALID_SOURCES}")
        for f in files:
            yield f.name, read_image(f)
        return
    if path.suffix.lower() in IMAGE_SUFFIXES:
        yield path.name, read_image(path)
        return
    cap = cv2.VideoCapture(str(path))
    try:
        if not cap.isOpened():
            raise RecordingError(f"cannot open {path} as a video; valid: {VALID_SOURCES}")
        index = 0
        while True:
            ok, frame = cap.read()
            if not ok:
                break
            yield f"{path.name}#{index}", frame
            index += 1
        if index == 0:
            raise RecordingError(f"no frames could be decoded from {path}; valid: {VALID_SOURCES}")
    finally:
        cap.release()


def read_homography(path: Path) -> list[list[float]]:
    """A 3x3 homography from a JSON file: ``[[...], [...], [...]]`` or ``{"homography": ...}``."""
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise RecordingError(
            f"cannot read homography file {path} ({exc}); valid: a JSON 3x3 list of numbers"
        ) from exc
    if isinstance(data, dict):
        data = data.get("homography")
    try:
        matrix = np.asarray(data, dtype=np.float64)
    except (TypeError, ValueError):
        matrix = np.zeros(0)
    if matrix.shape != (3, 3) or not np.isfinite(matrix).all():
        raise RecordingError(
            f"homography file {path} does not hold a 3x3 matrix of numbers; valid: "
            '[[h11, h12, h13], [h21, h22, h23], [h31, h32, h33]] or {"homography": that}'
        )
    return matrix.tolist()
