"""The data contract every layer shares: modes, cameras, images, actions, poses.

Defined once here, at the bottom layer (``sim`` imports nothing above it), and imported
by the twin, the rig, the store, the dataset exports, the models and the UI. A value
here is a convention the stored data depends on: change it and old episodes, datasets
and checkpoints mean something else.

Frames
    *world*: the robot base frame, z up, m. *tool*: the STS membrane (MJCF site
    ``tool``), origin on the membrane, +z out of it (toward what the finger touches).
    A *start frame* is the tool frame of an episode's first step.

Poses
    A pose is (7,) ``[x, y, z, qw, qx, qy, qz]``: position in m and a unit quaternion in
    **wxyz** order, both in the world frame unless named otherwise. Apart they are a
    position (3,) m and a quaternion (4,) wxyz. The maths is in :mod:`sim.transforms`.
    A *relative pose* (a policy input) is a pose expressed in the start frame, with the
    quaternion's sign fixed to w >= 0 (q and -q are the same rotation); a policy also
    sees the :data:`N_PREV_POSES` previous relative poses, most recent first.

Actions
    One action per control step at :data:`CONTROL_HZ`: (7,) = a tool-frame delta (6,)
    ``[dx, dy, dz, rx, ry, rz]`` (translation in m along the current tool axes, then a
    rotation vector in rad about them), composed onto the desired ("carrot") pose, then
    the STS mode (> 0 tactile, <= 0 visual; :data:`MODE_VALUE` in stored labels). The
    delta's translation norm is capped at :data:`MAX_STEP_TRANS_M` and its rotation norm
    at :data:`MAX_STEP_ROT_RAD` per step (:func:`cap_tool_delta`).

STS modes
    ``"visual"`` (LEDs off: the camera sees through the membrane) and ``"tactile"``
    (LEDs on: the lit membrane and its dots).

Cameras and images
    Two image streams per step, named :data:`CAMERAS`: ``"wrist"`` (the wrist camera
    looking past the finger) and ``"sts"`` (the STS camera). The twin renders both at
    :data:`IMAGE_WIDTH` x :data:`IMAGE_HEIGHT`; an image is (H, W, 3) uint8 RGB
    (:data:`IMAGE_SHAPE`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

# ---------------------------------------------------------------- STS modes
StsMode = Literal["visual", "tactile"]
STS_MODES: tuple[StsMode, ...] = ("visual", "tactile")
#: The mode as a number (the action's 7th value, stored labels, dataset columns).
MODE_TACTILE = 1.0
MODE_VISUAL = -1.0
MODE_VALUE: dict[str, float] = {"tactile": MODE_TACTILE, "visual": MODE_VISUAL}


def mode_of(value: float) -> StsMode:
    """The STS mode a numeric mode value means: > 0 tactile, else visual."""
    return "tactile" if value > 0 else "visual"


# ---------------------------------------------------------------- cameras and images
CameraName = Literal["wrist", "sts"]
CAMERAS: tuple[CameraName, ...] = ("wrist", "sts")
IMAGE_WIDTH = 212  # px, both twin cameras
IMAGE_HEIGHT = 120  # px
IMAGE_SHAPE = (IMAGE_HEIGHT, IMAGE_WIDTH, 3)  # uint8 RGB

# ---------------------------------------------------------------- actions
CONTROL_HZ = 10.0  # policy / rig control rate; one action per step
ACTION_DELTA_DIM = 6  # tool-frame translation (m) + rotation vector (rad)
ACTION_DIM = ACTION_DELTA_DIM + 1  # + the STS mode
MODE_INDEX = ACTION_DELTA_DIM  # where the mode sits in an action
MAX_STEP_TRANS_M = 0.05  # cap on the norm of one step's translation (released system)
MAX_STEP_ROT_RAD = 0.08  # cap on the norm of one step's rotation vector

# ---------------------------------------------------------------- poses
POSE_DIM = 7  # xyz m + wxyz
N_PREV_POSES = 5  # previous relative poses a policy sees, most recent first


@dataclass(frozen=True)
class OverCap:
    """The first part of a tool-frame delta that exceeded its per-step cap."""

    part: Literal["translation", "rotation"]
    norm: float  # m or rad
    cap: float  # m or rad
    unit: Literal["m", "rad"]


def cap_tool_delta(
    delta: np.ndarray,
    max_trans: float = MAX_STEP_TRANS_M,
    max_rot: float = MAX_STEP_ROT_RAD,
) -> tuple[np.ndarray, OverCap | None]:
    """Scale a (6,) tool-frame delta down to the per-step caps.

    Translation (m) and rotation vector (rad) are scaled separately, each keeping its
    direction. Returns the capped copy and the first part that was over its cap (None
    when nothing was), so that a caller refusing over-cap commands can name it.
    """
    out = np.array(delta, dtype=float)
    first: OverCap | None = None
    for sl, cap, part, unit in (
        (slice(0, 3), max_trans, "translation", "m"),
        (slice(3, 6), max_rot, "rotation", "rad"),
    ):
        n = float(np.linalg.norm(out[sl]))
        if n > cap:
            if first is None:
                first = OverCap(part, n, cap, unit)  # type: ignore[arg-type]
            out[sl] *= cap / n
    return out, first
