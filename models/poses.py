"""Relative poses for policy inputs. Quaternions are wxyz, unit norm.

The conventions and the math live in :mod:`sim.relative_pose` (dataset export in the
backend uses them too); this module adds the running history a rollout keeps.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from models.observations import N_PREV_POSES
from sim.relative_pose import (
    previous_poses,
    quat_conj,
    quat_mul,
    quat_to_matrix,
    relative_pose,
    relative_pose_series,
)

__all__ = [
    "IDENTITY",
    "PoseHistory",
    "previous_poses",
    "quat_conj",
    "quat_mul",
    "quat_to_matrix",
    "relative_pose",
    "relative_pose_series",
]

IDENTITY = np.array([0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0], dtype=np.float32)  # the start itself


class PoseHistory:
    """Running relative pose and pose history during a rollout (one per episode)."""

    def __init__(self, start_pose: Sequence[float] | np.ndarray) -> None:
        self.start = np.asarray(start_pose, dtype=np.float64)
        self.history: list[np.ndarray] = []

    def observe(self, pose: Sequence[float] | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Add the (7,) world pose of this step; return (rel_pose (7,), prev_rel_poses (5, 7))."""
        rel = relative_pose(self.start, np.asarray(pose))
        self.history.append(rel)
        t = len(self.history) - 1
        prev = [self.history[max(t - 1 - k, 0)] for k in range(N_PREV_POSES)]
        return rel, np.stack(prev).astype(np.float32)
