"""Force-matched replay poses (DESIGN.md section 6; the paper's tactile force matching).

    x_rep,t = x_raw,t (+) A^-1 (F~_raw,t - b)

F~_raw (T, 4) is median-filtered over 5 steps, each enabled axis inverted through its
calibration fit (offsets clipped to the calibrated range), the sensor-frame offset
rotated into the tool frame and composed onto the raw pose in the tool frame
(translation along the tool axes, twist about the tool z). Axes not enabled get no
offset.
"""

from __future__ import annotations

import numpy as np

from backend.workflows.calibration_fit import Calibration
from sim.transforms import compose_tool_delta

AXIS_INDEX = {"x": 0, "y": 1, "z": 2, "tz": 3}


def median_filter(values: np.ndarray, width: int = 5) -> np.ndarray:
    """Centred running median over ``width`` steps along axis 0 (edges use what exists)."""
    values = np.asarray(values, float)
    half = width // 2
    out = np.empty_like(values)
    for t in range(len(values)):
        out[t] = np.median(values[max(0, t - half) : t + half + 1], axis=0)
    return out


def matching_offsets(calibration: Calibration, wrench: np.ndarray, width: int = 5) -> np.ndarray:
    """(T, 6) tool-frame deltas (m, rotation vector rad) that make the stiff arm read
    ``wrench`` (T, 4) at rest."""
    wrench = np.asarray(wrench, float)
    if wrench.ndim != 2 or wrench.shape[1] != 4:
        raise ValueError(f"F~ must be (T, 4) (Fx, Fy, Fz, tau_z), got shape {wrench.shape}")
    filt = median_filter(wrench, width)
    sensor = np.zeros((len(wrench), 4))
    for axis in calibration.matched_axes:
        i = AXIS_INDEX[axis]
        fit = calibration.fits[axis]
        e = fit.invert(filt[:, i])
        # no offset where the demo read nothing on that axis
        sensor[:, i] = np.where(np.abs(filt[:, i]) > 0, e, 0.0)
    rot = np.asarray(calibration.sensor_to_tool, float).reshape(3, 3)
    out = np.zeros((len(wrench), 6))
    out[:, :3] = sensor[:, :3] @ rot.T
    out[:, 3:] = np.outer(sensor[:, 3], rot[:, 2])
    return out


def matched_poses(
    calibration: Calibration, raw_poses: np.ndarray, wrench: np.ndarray
) -> np.ndarray:
    """(T, 7) replay poses from raw poses (T, 7: xyz m + quaternion wxyz) and F~_raw (T, 4)."""
    raw_poses = np.asarray(raw_poses, float)
    offsets = matching_offsets(calibration, wrench)
    out = np.empty_like(raw_poses)
    for t, (pose, off) in enumerate(zip(raw_poses, offsets, strict=True)):
        pos, quat = compose_tool_delta(pose[:3], pose[3:], off)
        out[t, :3], out[t, 3:] = pos, quat
    return out
