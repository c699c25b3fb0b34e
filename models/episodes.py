"""Episodes as the training code sees them, independent of where they are stored.

An :class:`EpisodeRecord` is a list of :class:`StepRecord`; the store adapter
(:mod:`models.store_data`) and tests build them. Images may be decoded arrays or encoded
PNG/JPEG bytes (decoded once, when a dataset is cached).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import cv2
import numpy as np

from models.errors import DatasetError

Image = np.ndarray | bytes | None


@dataclass
class StepRecord:
    """One 10 Hz step.

    pose: (7,) measured tool pose, xyz m + wxyz, world frame.
    action: (6,) commanded tool-frame delta (translation m, rotation vector rad), or None
        when the step has no command (e.g. the last step); such steps are not samples.
    mode_label: +1 tactile, -1 visual (the operator's label on replays, else the STS mode).
    sensor_mode: +1 / -1, the mode the STS was actually in, or None if unknown. A dataset
        whose sensor modes never change has no mode switching (tactile- or visual-only).
    wrist_rgb, sts_rgb: (H, W, 3) uint8 RGB, encoded PNG/JPEG bytes, or None if absent.
    """

    pose: np.ndarray
    action: np.ndarray | None
    mode_label: float
    wrist_rgb: Image = None
    sts_rgb: Image = None
    sensor_mode: float | None = None


@dataclass
class EpisodeRecord:
    """One episode: id, steps in time order, and the pose relative poses refer to."""

    episode_id: Any
    steps: list[StepRecord]
    start_pose: np.ndarray | None = None  # (7,) world; default: the first step's pose
    info: dict[str, Any] = field(default_factory=dict)

    def origin(self) -> np.ndarray:
        if self.start_pose is not None:
            return np.asarray(self.start_pose, dtype=np.float64)
        return np.asarray(self.steps[0].pose, dtype=np.float64)


def decode_image(image: Image, what: str) -> np.ndarray:
    """(H, W, 3) uint8 RGB from an array or encoded bytes; DatasetError if it is not an image."""
    if image is None:
        raise DatasetError(f"{what}: image missing")
    if isinstance(image, bytes | bytearray | memoryview):
        buf = np.frombuffer(bytes(image), dtype=np.uint8)
        bgr = cv2.imdecode(buf, cv2.IMREAD_COLOR)
        if bgr is None:
            raise DatasetError(f"{what}: bytes are not a PNG or JPEG image")
        return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
    arr = np.asarray(image)
    if arr.dtype != np.uint8 or arr.ndim != 3 or arr.shape[2] != 3:
        raise DatasetError(f"{what}: expected (H, W, 3) uint8 RGB, got {arr.shape} {arr.dtype}")
    return arr


def resize_image(image: np.ndarray, width: int, height: int) -> np.ndarray:
    """Resize (H, W, 3) uint8 to (height, width, 3), area-averaging when shrinking."""
    if image.shape[1] == width and image.shape[0] == height:
        return image
    interp = cv2.INTER_AREA if image.shape[1] > width else cv2.INTER_LINEAR
    return cv2.resize(image, (width, height), interpolation=interp)
