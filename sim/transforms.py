"""Quaternions and poses: the one module for rigid-body maths (NumPy, float64).

Conventions (:mod:`sim.contract`): quaternions are (4,) ``(w, x, y, z)``, unit norm;
rotation vectors (3,) are axis * angle in rad; a pose is (7,) ``[x, y, z, qw, qx, qy,
qz]``, position in m, world frame unless named otherwise. A tool-frame delta (6,) is a
translation (m) along the current tool axes and a rotation vector (rad) about them.

The quaternion routines are thin wrappers around MuJoCo's C routines (``mju_*``) so that
per-step code stays fast. The relative poses at the end are the policy inputs, shared by
the twin's env, dataset export (``backend.interop``) and training (``models``).
"""

from __future__ import annotations

import mujoco
import numpy as np

from sim.contract import N_PREV_POSES, POSE_DIM


def cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The cross product of two 3-vectors: what ``np.cross`` gives, bit for bit (the same
    products and differences, in float64), at a tenth of its cost on one pair (2 against
    15-20 us), which per-contact and per-render code pays many times a step."""
    a0, a1, a2 = float(a[0]), float(a[1]), float(a[2])
    b0, b1, b2 = float(b[0]), float(b[1]), float(b[2])
    return np.array((a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0))


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a * b (apply b, then a)."""
    out = np.empty(4)
    mujoco.mju_mulQuat(out, np.asarray(a, float), np.asarray(b, float))
    return out


def quat_conj(q: np.ndarray) -> np.ndarray:
    """The conjugate (the inverse of a unit quaternion)."""
    out = np.empty(4)
    mujoco.mju_negQuat(out, np.asarray(q, float))
    return out


def wxyz_from_xyzw(q: np.ndarray) -> np.ndarray:
    """A quaternion in (x, y, z, w) order (SciPy, Polymetis, libfranka) in ours, wxyz."""
    a = np.asarray(q, float)
    return np.array([a[3], a[0], a[1], a[2]])


def xyzw_from_wxyz(q: np.ndarray) -> np.ndarray:
    """Our wxyz quaternion in (x, y, z, w) order, for drivers that take that."""
    a = np.asarray(q, float)
    return np.array([a[1], a[2], a[3], a[0]])


def quat_normalize(q: np.ndarray) -> np.ndarray:
    q = np.asarray(q, float)
    return q / np.linalg.norm(q)


def quat_to_mat(q: np.ndarray) -> np.ndarray:
    """(3, 3) rotation matrix whose columns are the frame's axes in the parent frame."""
    out = np.empty(9)
    mujoco.mju_quat2Mat(out, np.asarray(q, float))
    return out.reshape(3, 3)


def mat_to_quat(mat: np.ndarray) -> np.ndarray:
    """Unit quaternion of a (3, 3) rotation matrix."""
    out = np.empty(4)
    mujoco.mju_mat2Quat(out, np.ascontiguousarray(mat, float).reshape(9))
    return out


def rotvec_to_quat(v: np.ndarray) -> np.ndarray:
    """Unit quaternion of a rotation vector (rad)."""
    v = np.asarray(v, float)
    angle = float(np.linalg.norm(v))
    if angle < 1e-12:
        return np.array([1.0, 0.0, 0.0, 0.0])
    out = np.empty(4)
    mujoco.mju_axisAngle2Quat(out, v / angle, angle)
    return out


def quat_error_local(q_target: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Rotation vector r, in the frame of ``q``, with q * exp(r) = q_target."""
    out = np.empty(3)
    mujoco.mju_subQuat(out, np.asarray(q_target, float), np.asarray(q, float))
    return out


def compose_tool_delta(
    pos: np.ndarray, quat: np.ndarray, delta: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Apply a tool-frame delta (dx, dy, dz in m; rotation vector in rad) to a pose.

    The translation is expressed in the current tool frame; the rotation is applied
    about the tool's own axes (right multiplication).
    """
    rot = quat_to_mat(quat)
    new_pos = np.asarray(pos, float) + rot @ np.asarray(delta[:3], float)
    new_quat = quat_normalize(quat_mul(quat, rotvec_to_quat(delta[3:6])))
    return new_pos, new_quat


def tool_delta_between(
    pos_a: np.ndarray, quat_a: np.ndarray, pos_b: np.ndarray, quat_b: np.ndarray
) -> np.ndarray:
    """The tool-frame delta that takes pose a to pose b (inverse of compose_tool_delta)."""
    rot_a = quat_to_mat(quat_a)
    dp = rot_a.T @ (np.asarray(pos_b, float) - np.asarray(pos_a, float))
    dr = quat_error_local(quat_b, quat_a)
    return np.concatenate([dp, dr])


# ---------------------------------------------------------------- relative poses
def relative_pose(start: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """A (7,) pose expressed in the frame of a (7,) start pose -> (7,) float32.

    Position ``R0^T (p - p0)`` in m (start tool frame) and orientation ``q0^-1 * q``
    with its sign fixed so that w >= 0 (q and -q are the same rotation; a network should
    see one of them). Both inputs are world-frame poses; their quaternions are
    normalised first.
    """
    start = np.asarray(start, dtype=np.float64)
    pose = np.asarray(pose, dtype=np.float64)
    q0 = quat_normalize(start[3:])
    pos = quat_to_mat(q0).T @ (pose[:3] - start[:3])
    rel_q = quat_mul(quat_conj(q0), quat_normalize(pose[3:]))
    if rel_q[0] < 0:
        rel_q = -rel_q
    return np.concatenate([pos, quat_normalize(rel_q)]).astype(np.float32)


def relative_pose_series(poses: np.ndarray, start: np.ndarray | None = None) -> np.ndarray:
    """(T, 7) world poses of one episode -> (T, 7) float32 poses relative to ``start``
    (default: the first pose)."""
    poses = np.asarray(poses)
    origin = poses[0] if start is None else np.asarray(start)
    return np.stack([relative_pose(origin, p) for p in poses]).astype(np.float32)


def previous_poses(rel: np.ndarray, t: int) -> np.ndarray:
    """(5, 7) relative poses at steps t-1 ... t-5 of a (T, 7) series, most recent first;
    before the start, the start."""
    out = np.empty((N_PREV_POSES, POSE_DIM), dtype=np.float32)
    for k in range(N_PREV_POSES):
        out[k] = rel[max(t - 1 - k, 0)]
    return out
