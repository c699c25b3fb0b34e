"""Calibration fits: the unscaled STS wrench F~ against the impedance error e.

Per axis, F~_i = A_i(e_i) + b_i with e the pose error desired - measured in the sensor
frame (m for x, y, z; rad for the twist about z) recorded at rest, where the controller
pushes with K e. The normal axis (z) is piecewise linear: two continuous segments, the
first through the origin, the knee found near 5 mm; shear (x, y) and torque are lines
through the origin. :meth:`AxisFit.invert` gives the error that produces a reading, which
force matching adds to the raw poses. Degenerate data is refused with a message saying
why (:class:`CalibrationRefused`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from typing import Literal

import numpy as np

AXES = ("x", "y", "z", "tz")
#: Minimum samples per axis for a fit.
MIN_POINTS = 10


class CalibrationRefused(ValueError):
    """The data cannot give a usable fit; the message says why and what to do."""


@dataclass(frozen=True)
class AxisFit:
    """One axis: F~ = slope * e (+ slope2 * (e - knee) beyond the knee) + offset.

    e_min/e_max bound the calibrated range (offsets are clipped to it). n_saturated:
    samples beyond e_max where the reading had stopped rising (the gel bottoming out;
    see :func:`fit_piecewise`), read as flat at e_max; e_data_max is then the largest
    error sampled."""

    axis: str
    kind: Literal["linear", "piecewise"]
    slope: float
    offset: float = 0.0
    knee: float | None = None
    slope2: float | None = None
    r2: float = 0.0
    e_min: float = 0.0
    e_max: float = 0.0
    f_min: float = 0.0
    f_max: float = 0.0
    n: int = 0
    n_saturated: int = 0
    e_data_max: float | None = None

    def predict(self, e: np.ndarray | float) -> np.ndarray:
        e = np.asarray(e, float)
        if self.n_saturated:  # the reading stays where it saturated
            e = np.asarray(np.minimum(e, self.e_max), float)
        out = self.slope * e + self.offset
        if self.kind == "piecewise" and self.knee is not None and self.slope2 is not None:
            beyond = e > self.knee
            out = np.where(
                beyond, self.slope * self.knee + self.slope2 * (e - self.knee) + self.offset, out
            )
        return out

    def invert(self, f: np.ndarray | float) -> np.ndarray:
        """The error (clipped to the calibrated range) whose reading is ``f``."""
        f = np.asarray(f, float) - self.offset
        e = f / self.slope
        if self.kind == "piecewise" and self.knee is not None and self.slope2 is not None:
            f_knee = self.slope * self.knee
            e = np.where(f > f_knee, self.knee + (f - f_knee) / self.slope2, e)
        return np.clip(e, self.e_min, self.e_max)


@dataclass(frozen=True)
class Calibration:
    """Fits per axis and which axes force matching uses (default: normal only)."""

    fits: dict[str, AxisFit]
    matched_axes: tuple[str, ...] = ("z",)
    sensor_to_tool: tuple[float, ...] = (1, 0, 0, 0, 1, 0, 0, 0, 1)  # row-major 3x3
    meta: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {
            "fits": {k: asdict(v) for k, v in self.fits.items()},
            "matched_axes": list(self.matched_axes),
            "sensor_to_tool": list(self.sensor_to_tool),
            "meta": self.meta,
        }

    @classmethod
    def from_dict(cls, data: dict) -> Calibration:
        fits = {k: AxisFit(**v) for k, v in data["fits"].items()}
        return cls(
            fits=fits,
            matched_axes=tuple(data.get("matched_axes", ("z",))),
            sensor_to_tool=tuple(data.get("sensor_to_tool", (1, 0, 0, 0, 1, 0, 0, 0, 1))),
            meta=dict(data.get("meta", {})),
        )

    def with_axes(self, axes: Sequence[str]) -> Calibration:
        bad = [a for a in axes if a not in self.fits]
        if bad:
            raise ValueError(f"cannot force-match {bad}: fitted axes are {sorted(self.fits)}")
        return Calibration(self.fits, tuple(axes), self.sensor_to_tool, self.meta)


def _r2(y: np.ndarray, pred: np.ndarray) -> float:
    ss_res = float(np.sum((y - pred) ** 2))
    ss_tot = float(np.sum((y - y.mean()) ** 2))
    return 1.0 - ss_res / ss_tot if ss_tot > 0 else 0.0


def _check(axis: str, e: np.ndarray, f: np.ndarray) -> None:
    if e.size < MIN_POINTS:
        raise CalibrationRefused(
            f"axis {axis}: only {e.size} samples; at least {MIN_POINTS} are needed (run more trajectories)"
        )
    if np.ptp(f) < 1e-9 or np.max(np.abs(f)) < 1e-6:
        raise CalibrationRefused(
            f"axis {axis}: the sensor read no signal (no contact?); check that the finger touches the calibration object"
        )
    if np.ptp(e) < 1e-9:
        raise CalibrationRefused(
            f"axis {axis}: the commanded error did not vary; the arm did not move"
        )


def fit_linear(axis: str, e: np.ndarray, f: np.ndarray) -> AxisFit:
    """Through the origin: slope = sum(e f) / sum(e^2)."""
    e, f = np.asarray(e, float), np.asarray(f, float)
    _check(axis, e, f)
    slope = float(np.dot(e, f) / np.dot(e, e))
    r2 = _r2(f, slope * e)
    _require_slope(axis, slope, e, f)
    return AxisFit(
        axis,
        "linear",
        slope,
        0.0,
        r2=r2,
        e_min=float(e.min()),
        e_max=float(e.max()),
        f_min=float(f.min()),
        f_max=float(f.max()),
        n=int(e.size),
    )


def _require_slope(axis: str, slope: float, e: np.ndarray, f: np.ndarray) -> None:
    # a slope that moves the prediction by less than 5% of the reading's spread over the
    # whole calibrated range says nothing about force
    if abs(slope) * float(np.ptp(e)) < 0.05 * float(np.ptp(f)) or abs(slope) < 1e-12:
        raise CalibrationRefused(
            f"axis {axis}: the fitted slope is flat ({slope:.3g} per unit error); the reading does not follow the error"
        )


#: A saturated tail (:func:`fit_piecewise`): at least this many samples, spanning at
#: least this much error (m), whose own slope is at most this fraction of the fit's last
#: slope, and leaving at least this share of the samples to the fit.
SATURATION_TAIL = (3, 0.002, 0.25, 0.6)


def fit_piecewise(
    axis: str, e: np.ndarray, f: np.ndarray, knees: Sequence[float] | None = None
) -> AxisFit:
    """Two continuous segments, the first through the origin; the knee is chosen from
    ``knees`` (default 2..9 mm) by least squares. Both slopes must be positive.

    A press deep enough to bottom the gel out reads flat beyond some error: a reading
    that no longer follows the error cannot be force-matched, and two segments bent to
    fit it misread the range where it does. So when the deepest samples form a flat tail
    (:data:`SATURATION_TAIL`) and cutting it there leaves a smaller error over all the
    samples (the tail read as flat at the cut), the calibrated range ends at the cut:
    ``e_max`` is the cut, offsets are clipped to it, ``n_saturated`` counts the tail and
    R^2 is over every sample, the tail included."""
    e, f = np.asarray(e, float), np.asarray(f, float)
    fit = _two_segments(axis, e, f, knees)  # checks the samples
    if fit.kind != "piecewise":
        return fit
    min_tail, min_span, flat, keep = SATURATION_TAIL
    best, best_sse = fit, float(np.sum((fit.predict(e) - f) ** 2))
    cuts = np.sort(e)
    for i in range(max(MIN_POINTS, int(np.ceil(keep * e.size))), e.size - min_tail + 1):
        cut = float(cuts[i - 1])
        head, tail = e <= cut, e > cut
        if tail.sum() < min_tail or float(e[tail].max()) - cut < min_span:
            continue
        try:
            trial = _two_segments(axis, e[head], f[head], knees)
        except CalibrationRefused:
            continue
        last = trial.slope2 if trial.slope2 is not None else trial.slope
        if np.polyfit(e[tail], f[tail], 1)[0] > flat * last:
            continue
        trial = AxisFit(
            **{
                **asdict(trial),
                "n_saturated": int(tail.sum()),
                "e_data_max": float(e.max()),
                "f_min": float(f.min()),
                "f_max": float(f.max()),
                "n": int(e.size),
            }
        )
        sse = float(np.sum((trial.predict(e) - f) ** 2))
        if sse < best_sse:
            best, best_sse = trial, sse
    return AxisFit(**{**asdict(best), "r2": _r2(f, best.predict(e))})


def _two_segments(
    axis: str, e: np.ndarray, f: np.ndarray, knees: Sequence[float] | None
) -> AxisFit:
    """:func:`fit_piecewise` without the saturation search."""
    _check(axis, e, f)
    grid = np.asarray(knees if knees is not None else np.linspace(0.002, 0.009, 29))
    best = None
    for k in grid:
        if np.sum(e > k) < 3 or np.sum(e <= k) < 3:
            continue
        design = np.column_stack([np.minimum(e, k), np.maximum(e - k, 0.0)])
        coef, *_ = np.linalg.lstsq(design, f, rcond=None)
        err = float(np.sum((design @ coef - f) ** 2))
        if best is None or err < best[0]:
            best = (err, float(k), float(coef[0]), float(coef[1]))
    if best is None:
        return fit_linear(axis, e, f)
    _, knee, s1, s2 = best
    # a first segment that falls by less than 2 % of the reading's spread is a dead zone
    # read as flat (see below), not a reading that falls as the press deepens
    if s1 * knee < -0.02 * float(np.ptp(f)) or s2 <= 0:
        raise CalibrationRefused(
            f"axis {axis}: the normal reading is not monotonic in the press depth "
            f"(slopes {s1:.3g}, {s2:.3g}); check the calibration object is fixed and the sensor in tactile mode"
        )
    s1 = max(s1, 1e-3 * s2)  # strictly increasing, so every reading inverts to one error
    fit = AxisFit(
        axis,
        "piecewise",
        s1,
        0.0,
        knee=knee,
        slope2=s2,
        e_min=float(e.min()),
        e_max=float(e.max()),
        f_min=float(f.min()),
        f_max=float(f.max()),
        n=int(e.size),
    )
    # the first segment may be near flat: the processor's dead-band (DESIGN.md section 5,
    # step 3) reads F~ as 0 until the dots have moved 10 px in all, and a straight press
    # moves them little, so with small image-space motion (the real-matched optics) the
    # first 3-4 mm of a press read 0 (a dead zone the two segments represent); what must
    # not be flat is the segment beyond the knee, where the reading follows the press
    _require_slope(axis, s2 if np.ptp(e) > 0 else s1, e, f)
    return AxisFit(**{**asdict(fit), "r2": _r2(f, fit.predict(e))})


def fit_calibration(
    samples: dict[str, tuple[np.ndarray, np.ndarray]],
    matched_axes: Sequence[str] = ("z",),
    meta: dict | None = None,
) -> Calibration:
    """Fit every axis present in ``samples`` (axis -> (e, F~)); the normal axis ``z`` is
    piecewise linear, the others linear through the origin."""
    fits = {}
    for axis, (e, f) in samples.items():
        if axis not in AXES:
            raise ValueError(f"unknown axis {axis!r}; valid axes: {', '.join(AXES)}")
        fits[axis] = fit_piecewise(axis, e, f) if axis == "z" else fit_linear(axis, e, f)
    missing = [a for a in matched_axes if a not in fits]
    if missing:
        raise CalibrationRefused(
            f"force matching needs axes {missing} but they were not calibrated"
        )
    return Calibration(fits, tuple(matched_axes), meta=meta or {})
