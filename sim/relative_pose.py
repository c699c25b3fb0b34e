"""Relative poses: a tool pose in the frame of an episode's start pose (policy inputs).

Poses are (7,) ``[x, y, z, qw, qx, qy, qz]``: position in m and a unit quaternion wxyz,
world (robot base) frame. A relative pose expresses the current pose in the frame of the
start pose: position ``R0^T (p - p0)`` in m and orientation ``q0^-1 * q``, with the
quaternion's sign fixed so that w >= 0 (q and -q are the same rotation; a network should
see one of them). Shared by training (``models``) and dataset export (``backend.interop``).
"""

from __future__ import annotations

import numpy as np

N_PREV_POSES = 5  # previous relative poses a policy sees, most recent first
POSE_DIM = 7


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product of wxyz quaternions, (4,) x (4,) -> (4,)."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return np.array(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ]
    )


def quat_conj(q: np.ndarray) -> np.ndarray:
    return np.array([q[0], -q[1], -q[2], -q[3]])


def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    """(4,) unit wxyz -> (3, 3) rotation matrix."""
    w, x, y, z = q / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def relative_pose(start: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """(7,) start pose and (7,) pose (xyz m + wxyz, world frame) -> (7,) float32 relative pose."""
    start = np.asarray(start, dtype=np.float64)
    pose = np.asarray(pose, dtype=np.float64)
    q0 = start[3:] / np.linalg.norm(start[3:])
    q = pose[3:] / np.linalg.norm(pose[3:])
    pos = quat_to_matrix(q0).T @ (pose[:3] - start[:3])
    rel_q = quat_mul(quat_conj(q0), q)
    if rel_q[0] < 0:
        rel_q = -rel_q
    return np.concatenate([pos, rel_q / np.linalg.norm(rel_q)]).astype(np.float32)


def relative_pose_series(poses: np.ndarray, start: np.ndarray | None = None) -> np.ndarray:
    """(T, 7) world poses of one episode -> (T, 7) poses relative to ``start`` (default the first)."""
    poses = np.asarray(poses)
    origin = poses[0] if start is None else np.asarray(start)
    return np.stack([relative_pose(origin, p) for p in poses]).astype(np.float32)


def previous_poses(rel: np.ndarray, t: int) -> np.ndarray:
    """(5, 7) relative poses at steps t-1 ... t-5 of a (T, 7) series; before the start, the start."""
    out = np.empty((N_PREV_POSES, POSE_DIM), dtype=np.float32)
    for k in range(N_PREV_POSES):
        out[k] = rel[max(t - 1 - k, 0)]
    return out
