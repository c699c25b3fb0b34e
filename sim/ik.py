"""Damped least-squares inverse kinematics for the tool site (used at reset only)."""

from __future__ import annotations

import mujoco
import numpy as np

from sim.errors import IKError
from sim.scene import TOOL_SITE
from sim.transforms import quat_error_local

ARM_DOF = 7


def solve_ik(
    model: mujoco.MjModel,
    pos: np.ndarray,
    quat: np.ndarray,
    q_seed: np.ndarray,
    *,
    q_rest: np.ndarray | None = None,
    iters: int = 200,
    tol_pos: float = 1e-4,
    tol_rot: float = 1e-3,
    damping: float = 1e-3,
    rest_gain: float = 0.05,
) -> np.ndarray:
    """Joint angles (7,) placing site ``tool`` at ``pos`` (m, world) with orientation ``quat``.

    Starts at ``q_seed``; a small pull toward ``q_rest`` (default the seed) in the null
    space keeps the elbow where it was. Raises IKError when the pose is not reached within
    the joint limits.
    """
    data = mujoco.MjData(model)
    site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, TOOL_SITE)
    lo = model.jnt_range[:ARM_DOF, 0]
    hi = model.jnt_range[:ARM_DOF, 1]
    q = np.clip(np.asarray(q_seed, float).copy(), lo, hi)
    rest = q.copy() if q_rest is None else np.asarray(q_rest, float)
    jacp = np.zeros((3, model.nv))
    jacr = np.zeros((3, model.nv))
    cur = np.zeros(4)
    err = np.zeros(6)
    for it in range(iters):
        data.qpos[:ARM_DOF] = q
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        err[:3] = pos - data.site_xpos[site]
        mujoco.mju_mat2Quat(cur, data.site_xmat[site])
        err[3:] = data.site_xmat[site].reshape(3, 3) @ quat_error_local(quat, cur)
        if np.linalg.norm(err[:3]) < tol_pos and np.linalg.norm(err[3:]) < tol_rot:
            return q
        mujoco.mj_jacSite(model, data, jacp, jacr, site)
        jac = np.vstack([jacp[:, :ARM_DOF], jacr[:, :ARM_DOF]])
        jjt = jac @ jac.T + damping * np.eye(6)
        dq = jac.T @ np.linalg.solve(jjt, err)
        null = np.eye(ARM_DOF) - jac.T @ np.linalg.solve(jjt, jac)
        if it < iters // 2:  # then converge without the pull, which joint limits can fight
            dq += null @ (rest_gain * (rest - q))
        step = np.linalg.norm(dq)
        if step > 0.3:
            dq *= 0.3 / step
        q = np.clip(q + dq, lo, hi)
    raise IKError(
        f"tool pose pos={np.round(pos, 4).tolist()} quat={np.round(quat, 4).tolist()} not reachable "
        f"within the joint limits (residual {np.linalg.norm(err[:3]) * 1000:.1f} mm, "
        f"{np.degrees(np.linalg.norm(err[3:])):.1f} deg)"
    )
