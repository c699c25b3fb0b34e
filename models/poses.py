"""The running relative-pose history a rollout keeps (one per episode).

The relative pose itself and its conventions are :func:`sim.transforms.relative_pose`
(dataset export in the backend uses it too): xyz in m in the start tool frame, unit
quaternion wxyz with w >= 0.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from sim.contract import N_PREV_POSES
from sim.transforms import relative_pose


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
