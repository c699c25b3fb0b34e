"""F~ and the contact flag from the STS image, for the rig's snapshots and recordings.

Runs :class:`backend.sts.processor.StsProcessor` on the STS frame in tactile mode and
re-references on every switch to tactile (visual -> tactile, a task reset): the next
untouched tactile frame becomes the reference, frames before it read zero. In visual
mode there is no F~ (None) and no contact.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from backend.sts.config import StsConfig
from backend.sts.errors import StsError
from backend.sts.processor import StsProcessor

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class TactileReading:
    wrench: np.ndarray | None  # (4,) F~ (Fx, Fy, Fz, tau_z), unscaled; None in visual mode
    contact: bool
    has_reference: bool


NO_READING = TactileReading(None, False, False)


@dataclass(frozen=True)
class FrameRestart:
    """How the latest processed frame was read: ``restarted`` when the tracking restarted
    since the frame before (a reset, a switch to tactile), ``reference`` the (M, 2) px
    markers in force as it was processed, None when it waited for a reference frame."""

    restarted: bool
    reference: np.ndarray | None

    def markers(self) -> np.ndarray:
        """What a recorder stores: the markers, or (0, 2) for "waited for a reference"."""
        return self.reference if self.reference is not None else np.zeros((0, 2))


class TactileChannel:
    """One STS stream's processing state. Rig thread only."""

    def __init__(self, config: StsConfig | None = None) -> None:
        self.processor = StsProcessor(config)
        self._mode: str | None = None
        self._warned = False
        self._held: np.ndarray | None = None
        self._restarts_seen = -1  # the first frame processed is read from a fresh start
        #: the latest period's frame as processed (None: no frame was processed)
        self.frame_restart: FrameRestart | None = None

    def reset(self) -> None:
        """Forget the reference (after a reset of the scene or a switch to tactile)."""
        self.processor.reset()

    def resume(self) -> None:
        """Frames come again after a pause: keep the reference, restart the tracking
        from it (a held marker would otherwise jump to whatever dot is near it now)."""
        self.processor.reset(self.processor.reference_markers)

    def hold_reference(self) -> bool:
        """Keep the current reference across switches to tactile (until released), so a
        switch made while the finger already touches something reads against the
        untouched membrane. Returns False when there is no reference to hold."""
        ref = self.processor.reference_markers
        self._held = None if ref is None else np.array(ref, copy=True)
        return self._held is not None

    def release_reference(self) -> None:
        self._held = None

    def update(self, sts_mode: str, sts_rgb: np.ndarray | None) -> TactileReading:
        """Process this period's STS frame (H, W, 3) uint8 taken in ``sts_mode``."""
        if sts_mode != self._mode:
            if sts_mode == "tactile":
                self.processor.reset(self._held)
            self._mode = sts_mode
        self.frame_restart = None
        if sts_mode != "tactile" or sts_rgb is None:
            return NO_READING
        restarts, before = self.processor.restarts, self.processor.reference_markers
        try:
            r = self.processor.process(sts_rgb)
            self.frame_restart = FrameRestart(restarts != self._restarts_seen, before)
            self._restarts_seen = restarts
        except StsError as exc:
            if not self._warned:
                log.warning("STS frame not processed (F~ unavailable): %s", exc)
                self._warned = True
            return NO_READING
        return TactileReading(np.asarray(r.wrench, float), bool(r.contact), bool(r.has_reference))
