"""Cameras of a real rig (the wrist camera, the STS camera) through OpenCV.

A :class:`Camera` opens a device index, a V4L2 path (``/dev/video2``) or a video file
that stands in for a camera (tests, a recorded session), and delivers RGB frames of the
configured size, ``(height, width, 3)`` uint8.

- A live camera (index or V4L2 path) is read by a small grabber thread that keeps only
  the newest frame: the rig asks at 10 Hz, a camera delivers 30 Hz or more, and frames
  queued in the driver would otherwise reach the rig late. :meth:`Camera.read` returns
  that newest frame (None until the first one arrived).
- A video file gives its next frame on every :meth:`Camera.read`, one per control
  period, and starts again at the end (``loop``), so a short clip stands in for a
  camera for as long as the rig runs.

The grabber only touches its own ``cv2.VideoCapture``; robot state stays with the rig
thread. Camera errors never raise out of :meth:`read`: a camera that stops delivering
gives None (the rig records no image) and says so once in the log.
"""

from __future__ import annotations

import logging
import os
import re
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from backend.rig.errors import CameraError
from backend.rig.rigfile import CameraSpec

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class CameraInfo:
    """What ``rig check`` reports. Sizes in px; rates in frames per second."""

    name: str
    source: str
    native_size: tuple[int, int]  # (width, height) the source delivers
    size: tuple[int, int]  # (width, height) the rig gets
    nominal_fps: float  # what the device or the file says (0 when unknown)
    measured_fps: float  # frames read per second while checking


def describe_source(source: int | str | Path) -> str:
    if isinstance(source, int):
        return f"device {source}"
    return str(source)


class Camera:
    """One OpenCV camera (see the module docstring). ``open()`` before ``read()``."""

    def __init__(self, spec: CameraSpec) -> None:
        self.spec = spec
        self._cap: Any = None
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self._latest: np.ndarray | None = None
        self._frames = 0
        self._warned = False

    @property
    def live(self) -> bool:
        return self.spec.kind != "file"

    @property
    def is_open(self) -> bool:
        return self._cap is not None

    def open(self) -> Camera:
        import cv2

        src = self.spec.source
        if isinstance(src, Path):
            cap = cv2.VideoCapture(str(src))
        elif isinstance(src, str):
            # OpenCV's V4L2 backend opens by index: /dev/video2 (or a by-id link to it) -> 2
            node = re.fullmatch(r"/dev/video(\d+)", os.path.realpath(src))
            cap = cv2.VideoCapture(int(node.group(1)) if node else src, cv2.CAP_V4L2)
        else:
            cap = cv2.VideoCapture(src)
        if not cap.isOpened():
            cap.release()
            raise CameraError(
                f"camera {self.spec.name!r} ({describe_source(src)}) could not be opened; "
                "check the device index or path (v4l2-ctl --list-devices) or the video file"
            )
        self._cap = cap
        if self.live:
            self._stop.clear()
            self._thread = threading.Thread(
                target=self._grab, name=f"camera-{self.spec.name}", daemon=True
            )
            self._thread.start()
        return self

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(2.0)
            self._thread = None
        if self._cap is not None:
            self._cap.release()
            self._cap = None

    # ------------------------------------------------------------ frames
    def _convert(self, bgr: np.ndarray) -> np.ndarray:
        import cv2

        rgb = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
        if (rgb.shape[1], rgb.shape[0]) != self.spec.size:
            rgb = cv2.resize(rgb, self.spec.size, interpolation=cv2.INTER_AREA)
        return np.ascontiguousarray(rgb)

    def _grab(self) -> None:
        while not self._stop.is_set():
            ok, bgr = self._cap.read()
            if not ok:
                self._warn("stopped delivering frames")
                time.sleep(0.05)
                continue
            frame = self._convert(bgr)
            with self._lock:
                self._latest = frame
                self._frames += 1

    def _warn(self, what: str) -> None:
        if not self._warned:
            log.warning(
                "camera %r (%s) %s", self.spec.name, describe_source(self.spec.source), what
            )
            self._warned = True

    def read(self) -> np.ndarray | None:
        """The newest frame (live) or the next one (file), RGB (H, W, 3); None if none."""
        if self._cap is None:
            return None
        if self.live:
            with self._lock:
                return self._latest
        ok, bgr = self._cap.read()
        if not ok and self.spec.loop:
            import cv2

            self._cap.set(cv2.CAP_PROP_POS_FRAMES, 0)
            ok, bgr = self._cap.read()
        if not ok:
            self._warn("has no more frames")
            return None
        self._frames += 1
        return self._convert(bgr)

    @property
    def frames(self) -> int:
        """Frames delivered so far (grabbed, for a live camera)."""
        with self._lock:
            return self._frames

    # ------------------------------------------------------------ checking
    def probe(self, frames: int = 10, timeout_s: float = 3.0) -> CameraInfo:
        """Read ``frames`` frames (or for ``timeout_s``) and report size and rate; an
        open camera that gives no frame raises CameraError."""
        import cv2

        if self._cap is None:
            self.open()
        cap = self._cap
        native = (int(cap.get(cv2.CAP_PROP_FRAME_WIDTH)), int(cap.get(cv2.CAP_PROP_FRAME_HEIGHT)))
        nominal = float(cap.get(cv2.CAP_PROP_FPS) or 0.0)
        start_count, t0 = self.frames, time.monotonic()
        got = 0
        while got < frames and time.monotonic() - t0 < timeout_s:
            if self.live:
                time.sleep(0.01)
                got = self.frames - start_count
            else:
                if self.read() is None:
                    break
                got += 1
        elapsed = max(time.monotonic() - t0, 1e-6)
        if got == 0 or self.read() is None:
            raise CameraError(
                f"camera {self.spec.name!r} ({describe_source(self.spec.source)}) opened but "
                f"gave no frame within {timeout_s} s"
            )
        return CameraInfo(
            name=self.spec.name,
            source=describe_source(self.spec.source),
            native_size=native,
            size=self.spec.size,
            nominal_fps=nominal,
            measured_fps=got / elapsed,
        )


class CameraSet:
    """The rig's cameras by name (``wrist``, ``sts``); missing ones read as None."""

    def __init__(self, specs: dict[str, CameraSpec]) -> None:
        self.cameras = {name: Camera(spec) for name, spec in specs.items()}

    def open(self) -> CameraSet:
        opened = []
        try:
            for cam in self.cameras.values():
                cam.open()
                opened.append(cam)
        except BaseException:
            for cam in opened:
                cam.close()
            raise
        return self

    def close(self) -> None:
        for cam in self.cameras.values():
            cam.close()

    def read(self, name: str) -> np.ndarray | None:
        cam = self.cameras.get(name)
        return None if cam is None else cam.read()
