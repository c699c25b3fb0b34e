"""State snapshots the rig publishes each control period, and the hub that fans them out.

A :class:`Snapshot` is immutable once published; its images are encoded (JPEG/PNG) at
most once per format, on first request, by whichever consumer asks first. The
:class:`SnapshotHub` keeps the latest snapshot (thread-safe), wakes threads waiting for
a newer one (:meth:`SnapshotHub.wait_newer`) and calls subscriber callbacks in the rig
thread (callbacks must not block: hand the snapshot to your own queue or event loop).
"""

from __future__ import annotations

import base64
import logging
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Literal

import cv2
import numpy as np

log = logging.getLogger(__name__)

ImageEncoding = Literal["none", "jpeg", "png"]
MEDIA_TYPES = {"jpeg": "image/jpeg", "png": "image/png"}


def to_jsonable(value: Any) -> Any:
    """numpy arrays and scalars (nested in dicts/lists) to plain JSON values."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, dict):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [to_jsonable(v) for v in value]
    return value


def encode_image(rgb: np.ndarray, fmt: str, jpeg_quality: int = 80) -> bytes:
    """(H, W, 3) uint8 RGB -> JPEG or PNG bytes."""
    bgr = cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR)
    if fmt == "jpeg":
        ok, buf = cv2.imencode(".jpg", bgr, [cv2.IMWRITE_JPEG_QUALITY, jpeg_quality])
    elif fmt == "png":
        ok, buf = cv2.imencode(".png", bgr, [cv2.IMWRITE_PNG_COMPRESSION, 1])
    else:
        raise ValueError(f"image format {fmt!r} is not valid; valid: jpeg, png")
    if not ok:  # pragma: no cover
        raise ValueError("OpenCV could not encode the image")
    return buf.tobytes()


@dataclass(frozen=True)
class Snapshot:
    """The rig after one control period. Poses: tool frame in the base frame, m and wxyz.

    wrench: F~ (4,) from backend.sts (Fx, Fy, Fz, tau_z, unscaled) in tactile mode,
    None in visual mode or without STS images. images: camera name -> (H, W, 3) uint8.
    truth: the twin's ground truth (None on hardware). fault, lease, recording and
    program are small JSON-ready dicts (None when idle).
    """

    seq: int
    wall_time: float  # s, time.time()
    t: float  # s, robot clock
    kind: str  # "twin" or "hardware"
    q: np.ndarray
    tool_pos: np.ndarray
    tool_quat: np.ndarray
    desired_pos: np.ndarray
    desired_quat: np.ndarray
    freedrive: bool
    sts_mode: str
    wrench: np.ndarray | None
    contact: bool
    sts_reference: bool
    images: dict[str, np.ndarray]
    truth: dict[str, Any] | None
    task: str | None
    seed: int | None
    fault: dict[str, Any] | None
    lease: dict[str, Any]
    recording: dict[str, Any] | None
    program: dict[str, Any] | None
    realtime: bool
    tick_ms: float
    resets: int = 0  # scene resets so far (a view follows a reset even to the same task)
    #: (6,) the robot's estimated external wrench at the tool, tool frame (N, Nm); None on
    #: the twin and on hardware that gives none (F~ is the STS's own estimate)
    external_wrench: np.ndarray | None = None
    _encoded: dict[tuple[str, str], bytes] = field(default_factory=dict, repr=False)
    _lock: threading.Lock = field(default_factory=threading.Lock, repr=False)

    def encoded_image(self, camera: str, fmt: str) -> bytes:
        """The camera's image as JPEG/PNG bytes (cached); KeyError names the cameras."""
        if camera not in self.images:
            raise KeyError(
                f"no {camera!r} image in this snapshot; cameras: {', '.join(self.images) or 'none'}"
            )
        key = (camera, fmt)
        with self._lock:
            data = self._encoded.get(key)
            if data is None:
                data = encode_image(self.images[camera], fmt)
                self._encoded[key] = data
        return data

    def to_json(self, images: ImageEncoding = "none") -> dict[str, Any]:
        """JSON-ready dict; images as ``{"format", "media_type", "data" (base64)}``."""
        out: dict[str, Any] = {
            "seq": self.seq,
            "wall_time": self.wall_time,
            "t": self.t,
            "kind": self.kind,
            "q": self.q.tolist(),
            "tool_pos": self.tool_pos.tolist(),
            "tool_quat": self.tool_quat.tolist(),
            "desired_pos": self.desired_pos.tolist(),
            "desired_quat": self.desired_quat.tolist(),
            "freedrive": self.freedrive,
            "sts_mode": self.sts_mode,
            "wrench": None if self.wrench is None else self.wrench.tolist(),
            "external_wrench": (
                None if self.external_wrench is None else self.external_wrench.tolist()
            ),
            "contact": self.contact,
            "sts_reference": self.sts_reference,
            "truth": to_jsonable(self.truth),
            "task": self.task,
            "seed": self.seed,
            "resets": self.resets,
            "fault": self.fault,
            "lease": self.lease,
            "recording": self.recording,
            "program": self.program,
            "realtime": self.realtime,
            "tick_ms": round(self.tick_ms, 3),
            "cameras": sorted(self.images),
        }
        if images != "none":
            out["images"] = {
                cam: {
                    "format": images,
                    "media_type": MEDIA_TYPES[images],
                    "data": base64.b64encode(self.encoded_image(cam, images)).decode("ascii"),
                }
                for cam in sorted(self.images)
            }
        return out


Subscriber = Callable[[Snapshot], None]


class SnapshotHub:
    """Latest snapshot + waiters + subscriber callbacks (see the module docstring)."""

    def __init__(self) -> None:
        self._cond = threading.Condition()
        self._latest: Snapshot | None = None
        self._subscribers: dict[int, Subscriber] = {}
        self._next_id = 0
        self._watchers: list[Callable[[], bool]] = []
        self._images_until = 0.0

    @property
    def latest(self) -> Snapshot | None:
        with self._cond:
            return self._latest

    def publish(self, snap: Snapshot) -> None:
        with self._cond:
            self._latest = snap
            self._cond.notify_all()
            subscribers = list(self._subscribers.values())
        for callback in subscribers:
            try:
                callback(snap)
            except Exception:  # a broken subscriber must not stop the rig
                log.exception("snapshot subscriber failed")

    def wait_newer(self, seq: int, timeout: float | None = None) -> Snapshot | None:
        """The first snapshot with ``seq`` above the given one, or None on timeout."""
        with self._cond:
            self._cond.wait_for(
                lambda: self._latest is not None and self._latest.seq > seq, timeout
            )
            snap = self._latest
        return snap if snap is not None and snap.seq > seq else None

    def subscribe(self, callback: Subscriber) -> Callable[[], None]:
        """Call ``callback(snapshot)`` in the rig thread for each new snapshot; returns
        the function that unsubscribes."""
        with self._cond:
            key = self._next_id
            self._next_id += 1
            self._subscribers[key] = callback

        def unsubscribe() -> None:
            with self._cond:
                self._subscribers.pop(key, None)

        return unsubscribe

    @property
    def subscriber_count(self) -> int:
        with self._cond:
            return len(self._subscribers)

    # ------------------------------------------------------------ is anyone looking?
    def add_watcher(self, watching: Callable[[], bool]) -> None:
        """Register ``watching()``, True while a viewer (e.g. a UI tab) shows the cameras."""
        with self._cond:
            self._watchers.append(watching)

    def request_images(self, hold_s: float = 2.0) -> None:
        """A client asked for images (an HTTP poll): keep rendering for ``hold_s``."""
        with self._cond:
            self._images_until = max(self._images_until, time.monotonic() + hold_s)

    def images_wanted(self) -> bool:
        """True when someone may look at the cameras: a stream subscriber, a registered
        watcher, or an image request within its hold time (rig thread, every period)."""
        with self._cond:
            if self._subscribers or time.monotonic() < self._images_until:
                return True
            watchers = list(self._watchers)
        return any(w() for w in watchers)
