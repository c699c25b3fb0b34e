"""The per-frame STS pipeline: tactile frame in, :class:`StsReading` out.

The same :class:`StsProcessor` serves the twin's simulated sensor and real STS
recordings; only the :class:`~backend.sts.config.StsConfig` differs. Frames
are ``(image_height, image_width, 3)`` uint8; positions are rectified-image
px, x to the right, y down. Signs of F~ = (Fx, Fy, Fz, tau_z) (details in
:mod:`backend.sts.wrench`): Fx, Fy > 0 for dots moving along image +x / +y (px);
Fz > 0 for the membrane pressed in toward the camera (dimensionless depth);
tau_z > 0 for dots turning from +x toward +y, clockwise on screen (px). The
simulated sensor (sim/sts) maps tool-frame axes onto these image axes.

Only tactile (LEDs on) frames belong here; visual frames are not processed.

Mode switches: when the STS returns from visual to tactile mode the rig calls
:meth:`StsProcessor.reset`. Without a stored reference the next frame that
looks like an untouched tactile frame (enough markers, at least
``rereference_fraction`` of the previous reference's, on a regular grid, with
LED-lit contrast) becomes the new reference; frames before it (e.g. one still visual because the
LED link is a frame late) give a zero reading with ``has_reference=False``.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from backend.sts.config import StsConfig
from backend.sts.depth import SpacingDepth
from backend.sts.errors import TooFewMarkersError
from backend.sts.markers import MarkerDetector, dot_contrast, grid_regularity
from backend.sts.statistics import FrameDeformation, frame_deformation, reference_pitch
from backend.sts.tracker import MarkerTracker
from backend.sts.wrench import ContactFlag, compute_wrench

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class StsReading:
    """One processed frame.

    markers: (K, 2) px detections in this frame.
    reference: (M, 2) px reference markers (empty until a reference is set).
    tracked: (M, 2) px filtered positions, ``reference + displacement``.
    displacement: (M, 2) px filtered displacement of each reference marker.
    depth: (M,) dimensionless per-marker depth ``1 - d0 / d`` (>= depth_min).
    matched: (M,) bool, reference markers the tracker matched in this frame.
    wrench: (4,) unscaled F~ = (Fx px, Fy px, Fz depth, tau_z px).
    contact: contact flag (hysteresis on the mean and the patch displacement).
    contact_centre: (2,) px, depth-weighted contact centre.
    has_reference: False while waiting for a reference frame.
    new_reference: True when this frame became the reference.
    deadband_reset: True when the frame was within the dead-band (F~ exactly 0).
    processing_ms: wall time of :meth:`StsProcessor.process` for this frame.
    pitch_px: the reference markers' dot pitch (median nearest-neighbour distance, px;
        0 without a reference).
    patch_px: the largest patch displacement this frame (px, raw; see
        :func:`backend.sts.tracker.patch_displacement`), the contact flag's fast signal.
    """

    markers: np.ndarray
    reference: np.ndarray
    tracked: np.ndarray
    displacement: np.ndarray
    depth: np.ndarray
    matched: np.ndarray
    wrench: np.ndarray
    contact: bool
    contact_centre: np.ndarray
    has_reference: bool
    new_reference: bool
    deadband_reset: bool
    processing_ms: float
    pitch_px: float = 0.0
    patch_px: float = 0.0

    @property
    def n_markers(self) -> int:
        """Markers detected in this frame."""
        return len(self.markers)

    @property
    def n_tracked(self) -> int:
        """Reference markers matched by the tracker in this frame."""
        return int(self.matched.sum())

    @property
    def deformation(self) -> FrameDeformation | None:
        """Displacement statistics in px and pitches, unmatched share (None without a
        reference); see :mod:`backend.sts.statistics`."""
        return frame_deformation(self.displacement, self.matched, self.pitch_px)

    def summary(self) -> dict[str, object]:
        """JSON-ready ``{"markers", "tracked", "wrench", "contact", "deformation"}``."""
        stats = self.deformation
        return {
            "markers": self.n_markers,
            "tracked": self.n_tracked,
            "wrench": [float(v) for v in self.wrench],
            "contact": bool(self.contact),
            "deformation": None if stats is None else stats.to_dict(),
        }


class StsProcessor:
    """Turns tactile frames into unscaled wrenches, one sensor, one stream.

    config: sensor settings (defaults: the simulated 212 x 120 sensor).
    reference: optional stored reference, a no-contact frame (H, W, 3) uint8
        or its (M, 2) px markers; without one the first good frame is used.
    """

    def __init__(self, config: StsConfig | None = None, reference: np.ndarray | None = None):
        self.config = config or StsConfig()
        self.detector = MarkerDetector(self.config)
        self._contact = ContactFlag(
            self.config.contact_on_px,
            self.config.contact_off_px,
            self.config.contact_frames,
            self.config.contact_patch_on_px,
            self.config.contact_patch_off_px,
            self.config.contact_patch_frames,
        )
        #: the point the shear's perspective correction magnifies about (None: off)
        self._principal = self.config.principal_point
        self._tracker: MarkerTracker | None = None
        self._depth: SpacingDepth | None = None
        self._last_reference_count = 0
        self._pitch = 0.0
        #: how often the tracking restarted (:meth:`reset`): a recorder compares counts to
        #: tell a frame read on from one read from a fresh reference
        self.restarts = 0
        self.reset(reference)

    @property
    def reference_markers(self) -> np.ndarray | None:
        """(M, 2) px reference markers (store these to reuse the reference), or None."""
        return None if self._tracker is None else self._tracker.reference.copy()

    @property
    def waiting_for_reference(self) -> bool:
        return self._tracker is None

    def reset(self, reference: np.ndarray | None = None) -> None:
        """Forget tracking state (e.g. on a visual -> tactile switch).

        reference: None (the next good tactile frame becomes the reference), a
        no-contact frame (H, W, 3) uint8, or stored (M, 2) px markers.
        """
        self.restarts += 1
        self._tracker = None
        self._depth = None
        self._contact.reset()
        if reference is None:
            return
        reference = np.asarray(reference)
        if reference.ndim == 2 and reference.shape[1] == 2:
            self.set_reference_markers(reference)
        else:
            self.set_reference(reference)

    def check_reference(self, markers: np.ndarray, *, automatic: bool = False) -> None:
        """Raise TooFewMarkersError unless ``markers`` (M, 2) can serve as a reference.

        An automatic re-reference (first frame after :meth:`reset`) also needs
        ``rereference_fraction`` of the previous reference's marker count, so a
        visual frame showing the dots faintly is not taken for a tactile one.
        """
        cfg = self.config
        found, needed = len(markers), cfg.min_reference_markers
        if automatic and self._last_reference_count:
            needed = max(
                needed, int(np.ceil(cfg.rereference_fraction * self._last_reference_count))
            )
        if found < needed:
            raise TooFewMarkersError(
                f"reference has {found} markers but at least {needed} are needed; use an "
                "untouched tactile frame (LEDs on, dot grid visible) of this sensor, or check "
                "the config's image size, homography and area window",
                found=found,
                needed=needed,
            )
        regular = grid_regularity(markers)
        if regular < cfg.min_grid_regularity:
            raise TooFewMarkersError(
                f"reference markers ({found}) do not form a dot grid: {regular:.0%} have a "
                f"nearest-neighbour distance within 25% of the median, at least "
                f"{cfg.min_grid_regularity:.0%} needed; this looks like a visual (LEDs off) "
                "frame: use an untouched tactile frame",
                found=found,
                needed=needed,
                regularity=regular,
            )

    def check_contrast(self, rectified: np.ndarray, markers: np.ndarray) -> None:
        """Raise TooFewMarkersError when the dots are too faint for an LED-lit frame."""
        cfg = self.config
        contrast = dot_contrast(rectified, markers, cfg.threshold_block)
        if contrast < cfg.min_dot_contrast:
            raise TooFewMarkersError(
                f"reference dots stand out by only {contrast:.1f} green levels, at least "
                f"{cfg.min_dot_contrast:g} needed; this looks like a visual (LEDs off) frame: "
                "use an untouched tactile frame",
                found=len(markers),
                needed=cfg.min_reference_markers,
            )

    def set_reference(self, image: np.ndarray) -> np.ndarray:
        """Use a no-contact tactile frame as the reference; returns its (M, 2) px markers.

        Raises TooFewMarkersError (too few markers, no regular grid, dots too
        faint) or FrameFormatError (wrong frame).
        """
        rectified = self.detector.prepare(image)
        markers = self.detector.detect_rectified(rectified)
        self.check_reference(markers)
        self.check_contrast(rectified, markers)
        self.set_reference_markers(markers)
        return markers

    def set_reference_markers(self, markers: np.ndarray, *, automatic: bool = False) -> None:
        """Use stored (M, 2) px reference markers."""
        markers = np.array(markers, dtype=np.float64).reshape(-1, 2)
        self.check_reference(markers, automatic=automatic)
        self._last_reference_count = len(markers)
        self._tracker = MarkerTracker(markers, self.config)
        self._depth = SpacingDepth(markers, self.config.depth_min)
        self._pitch = reference_pitch(markers)
        self._contact.reset()
        log.debug("STS reference set: %d markers", len(markers))

    def process(self, image: np.ndarray) -> StsReading:
        """Process one frame (H, W, 3) uint8; raises FrameFormatError for a wrong frame."""
        t0 = time.perf_counter()
        rectified = self.detector.prepare(image)
        markers = self.detector.detect_rectified(rectified)
        new_reference = False
        if self._tracker is None:
            try:
                self.check_reference(markers, automatic=True)
                self.check_contrast(rectified, markers)
                self.set_reference_markers(markers, automatic=True)
                new_reference = True
            except TooFewMarkersError as exc:
                log.debug("frame not usable as reference: %s", exc)
                return self._empty(markers, t0)
        assert self._tracker is not None and self._depth is not None
        tree = cKDTree(markers) if len(markers) else None  # one tree for tracking and depth
        step = self._tracker.step(markers, tree)
        ref = self._tracker.reference
        tracked = ref + step.displacement
        if step.deadband_reset or new_reference:
            depth = np.full(len(ref), 0.0)
            wrench, centre = np.zeros(4), ref.mean(axis=0)
        else:
            depth = self._depth.depth(markers, tree)
            wrench, centre = compute_wrench(ref, step.displacement, depth, self._principal)
        mean_disp = float(np.linalg.norm(step.displacement, axis=1).mean())
        contact = self._contact.update(mean_disp, step.patch_px)
        return StsReading(
            markers=markers,
            reference=ref.copy(),
            tracked=tracked,
            displacement=step.displacement,
            depth=depth,
            matched=step.matched,
            wrench=wrench,
            contact=contact,
            contact_centre=centre,
            has_reference=True,
            new_reference=new_reference,
            deadband_reset=step.deadband_reset,
            processing_ms=(time.perf_counter() - t0) * 1e3,
            pitch_px=self._pitch,
            patch_px=step.patch_px,
        )

    def _empty(self, markers: np.ndarray, t0: float) -> StsReading:
        none2 = np.zeros((0, 2))
        return StsReading(
            markers=markers,
            reference=none2,
            tracked=none2,
            displacement=none2,
            depth=np.zeros(0),
            matched=np.zeros(0, dtype=bool),
            wrench=np.zeros(4),
            contact=False,
            contact_centre=np.zeros(2),
            has_reference=False,
            new_reference=False,
            deadband_reset=False,
            processing_ms=(time.perf_counter() - t0) * 1e3,
        )
