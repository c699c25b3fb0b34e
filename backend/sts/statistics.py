"""How far the STS membrane moves in the image: per-frame and per-recording statistics.

These are the numbers that compare one sensor's footage with another's (the twin's
simulated sensor against real STS recordings, DESIGN.md section 4): the reference
dot pitch, the median, 95th-percentile and largest marker displacement in px and in
pitches, and the share of reference markers the tracker did not match in the frame.

Displacements are the processor's filtered per-marker displacements
(:attr:`backend.sts.processor.StsReading.displacement`, px, image x right, y down),
over every reference marker; a marker the tracker lost holds its last position, so
heavy tracking loss shows as a high ``unmatched`` share, not as large displacements.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from scipy.spatial import cKDTree

#: Per-frame keys of :class:`FrameDeformation` that :func:`summarise` aggregates.
AGGREGATED = (
    "disp_median_px",
    "disp_p95_px",
    "disp_max_px",
    "disp_median_pitch",
    "disp_p95_pitch",
    "disp_max_pitch",
    "unmatched",
)


def reference_pitch(reference: np.ndarray) -> float:
    """Median nearest-neighbour distance (px) of (M, 2) px reference markers; 0 for M < 2."""
    pts = np.asarray(reference, float).reshape(-1, 2)
    if len(pts) < 2:
        return 0.0
    dist, _ = cKDTree(pts).query(pts, k=2)
    return float(np.median(dist[:, 1]))


#: What this processor measures on real STS footage at 212 x 120 (the authors' public
#: drawer and wiping clips; facts only, DESIGN.md section 4), the band a sensor's
#: recordings are compared with: markers, pitch px, the 95th-percentile displacement
#: (pitches) in contact frames, the largest (pitches), the unmatched share.
REAL_STS: dict[str, tuple[float, float]] = {
    "markers": (135, 139),
    "pitch_px": (7.0, 7.7),
    "p95_pitch": (0.26, 0.57),
    "max_pitch": (0.45, 0.7),
    "unmatched": (0.31, 0.38),
}


@dataclass(frozen=True)
class FrameDeformation:
    """One frame's deformation statistics (px, and px / pitch in the ``_pitch`` fields).

    unmatched: share (0-1) of reference markers the tracker did not match this frame.
    """

    pitch_px: float
    disp_median_px: float
    disp_p95_px: float
    disp_max_px: float
    disp_median_pitch: float
    disp_p95_pitch: float
    disp_max_pitch: float
    unmatched: float

    def to_dict(self) -> dict[str, float]:
        return {k: float(v) for k, v in asdict(self).items()}


def frame_deformation(
    displacement: np.ndarray, matched: np.ndarray, pitch_px: float
) -> FrameDeformation | None:
    """Statistics of (M, 2) px displacements and (M,) bool matches; None without markers."""
    disp = np.asarray(displacement, float).reshape(-1, 2)
    if len(disp) == 0 or pitch_px <= 0:
        return None
    mag = np.linalg.norm(disp, axis=1)
    med, p95, top = (float(v) for v in np.percentile(mag, [50, 95, 100]))
    return FrameDeformation(
        pitch_px=float(pitch_px),
        disp_median_px=med,
        disp_p95_px=p95,
        disp_max_px=top,
        disp_median_pitch=med / pitch_px,
        disp_p95_pitch=p95 / pitch_px,
        disp_max_pitch=top / pitch_px,
        unmatched=1.0 - float(np.mean(np.asarray(matched, bool))),
    )


def summarise(frames: Iterable[Mapping[str, Any]]) -> dict[str, Any]:
    """Aggregate per-frame rows that carry ``"contact"`` and ``"deformation"`` (a
    :meth:`FrameDeformation.to_dict` or None) over the contact frames.

    Returns ``{"contact_frames": n, "pitch_px": median, KEY: {"median", "p95", "max"}}``
    for each key of :data:`AGGREGATED` (None values when no frame was in contact):
    e.g. ``disp_p95_pitch["median"]`` is the typical frame's 95th-percentile
    displacement in pitches, ``disp_max_pitch["max"]`` the largest displacement seen.
    """
    rows = [f["deformation"] for f in frames if f.get("contact") and f.get("deformation")]
    out: dict[str, Any] = {"contact_frames": len(rows)}
    out["pitch_px"] = float(np.median([r["pitch_px"] for r in rows])) if rows else None
    for key in AGGREGATED:
        vals = np.array([r[key] for r in rows], float)
        out[key] = (
            {
                "median": float(np.median(vals)),
                "p95": float(np.percentile(vals, 95)),
                "max": float(vals.max()),
            }
            if len(vals)
            else {"median": None, "p95": None, "max": None}
        )
    return out
