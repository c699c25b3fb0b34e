"""Rigid-body helpers. Quaternions are (w, x, y, z), unit norm; rotation vectors in rad.

Thin wrappers around MuJoCo's C routines (``mju_*``) so that per-step code stays fast.
"""

from __future__ import annotations

import mujoco
import numpy as np


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a * b (apply b, then a)."""
    out = np.empty(4)
    mujoco.mju_mulQuat(out, np.asarray(a, float), np.asarray(b, float))
    return out


def quat_conj(q: np.ndarray) -> np.ndarray:
    out = np.empty(4)
    mujoco.mju_negQuat(out, np.asarray(q, float))
    return out


def quat_normalize(q: np.ndarray) -> np.ndarray:
    q = np.asarray(q, float)
    return q / np.linalg.norm(q)


def quat_to_mat(q: np.ndarray) -> np.ndarray:
    """(3, 3) rotation matrix whose columns are the frame's axes in the parent frame."""
    out = np.empty(9)
    mujoco.mju_quat2Mat(out, np.asarray(q, float))
    return out.reshape(3, 3)


def mat_to_quat(mat: np.ndarray) -> np.ndarray:
    out = np.empty(4)
    mujoco.mju_mat2Quat(out, np.ascontiguousarray(mat, float).reshape(9))
    return out


def rotvec_to_quat(v: np.ndarray) -> np.ndarray:
    v = np.asarray(v, float)
    angle = float(np.linalg.norm(v))
    if angle < 1e-12:
        return np.array([1.0, 0.0, 0.0, 0.0])
    out = np.empty(4)
    mujoco.mju_axisAngle2Quat(out, v / angle, angle)
    return out


def quat_to_rotvec(q: np.ndarray) -> np.ndarray:
    """Rotation vector (axis * angle, angle in [0, pi]) of a unit quaternion."""
    q = np.asarray(q, float)
    if q[0] < 0:
        q = -q
    s = float(np.linalg.norm(q[1:]))
    if s < 1e-12:
        return np.zeros(3)
    angle = 2.0 * np.arctan2(s, q[0])
    return q[1:] / s * angle


def quat_error_local(q_target: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Rotation vector r, in the frame of ``q``, with q * exp(r) = q_target."""
    out = np.empty(3)
    mujoco.mju_subQuat(out, np.asarray(q_target, float), np.asarray(q, float))
    return out


def yaw_quat(angle: float) -> np.ndarray:
    """Rotation by ``angle`` rad about z."""
    return np.array([np.cos(angle / 2), 0.0, 0.0, np.sin(angle / 2)])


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
