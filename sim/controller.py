"""Cartesian impedance control of the Panda at 500 Hz (sim/twin.py calls it every other 1 ms step).

    tau = J^T (K e - D xdot) + N (Kq (q0 - q) - Dq qdot) + c(q, qdot)

with e the pose error of site ``tool`` (position in m, rotation as a rotation vector
in rad, both in the world frame), xdot = J qdot, N = I - J^T (J J^T)^-1 J the
null-space projector of the (non-dynamically-consistent) pseudo-inverse, and c the
gravity and Coriolis terms from MuJoCo (``qfrc_bias``). Torques are clipped by the
actuators' ctrlrange (87 Nm joints 1-4, 12 Nm joints 5-7).

Gains are Polymetis' defaults used by the released system (DESIGN.md section 3).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

ARM_DOF = 7


@dataclass(frozen=True)
class ImpedanceGains:
    """Diagonal gains. Translational in N/m and N s/m, rotational in Nm/rad and Nm s/rad,
    joint-space (null-space) in Nm/rad and Nm s/rad."""

    k_trans: float = 750.0
    k_rot: float = 15.0
    d_trans: float = 37.0
    d_rot: float = 2.0
    k_null: tuple[float, ...] = (40.0, 30.0, 50.0, 25.0, 35.0, 25.0, 10.0)
    d_null: tuple[float, ...] = (4.0, 6.0, 5.0, 5.0, 3.0, 2.0, 1.0)


#: The replay / policy stiffness (the released system's values).
STIFF = ImpedanceGains()
#: Freedrive: gravity-compensated and limp at the tool, with a little damping so that a
#: released arm comes to rest instead of drifting, and a weak pull of the elbow (in the
#: null space only, so the tool still moves freely) toward the posture freedrive began
#: in, so the redundant joints do not wander into their limits while someone guides it.
FREEDRIVE = ImpedanceGains(
    k_trans=0.0,
    k_rot=0.0,
    d_trans=2.0,
    d_rot=0.05,
    k_null=(12.0, 12.0, 12.0, 12.0, 6.0, 6.0, 2.0),
    d_null=(0.3, 0.3, 0.3, 0.3, 0.1, 0.1, 0.05),
)


class ImpedanceController:
    """Holds the desired ("carrot") pose and computes joint torques for one MjData.

    Call :meth:`compute` after ``mj_step1`` (kinematics of the current state are then
    up to date) and before ``mj_step2``. Only the first 7 dofs (the arm) are driven.

    Per-step cost matters (the controller runs 500 times per simulated second), so the
    arrays are views bound to ``data`` once and the null-space projector
    J^T (J J^T)^-1 J and the joint-space damping J^T D J are refreshed every
    ``projector_every`` steps (20 ms; the Jacobian barely changes in that time at the
    speeds the arm is commanded to), while the stiffness term uses each step's Jacobian.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        gains: ImpedanceGains = STIFF,
        site: str = "tool",
        projector_every: int = 10,
    ) -> None:
        self.model = model
        self.data = data
        self.site_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, site)
        if self.site_id < 0:
            raise ValueError(f"model has no site named {site!r}")
        self.projector_every = max(1, int(projector_every))
        self._jac_full = np.zeros((6, model.nv))
        self._jac = np.zeros((6, ARM_DOF))  # contiguous copy: matmuls on a strided view are slower
        self._quat = np.zeros(4)
        self._err_rot = np.zeros(3)
        self._err = np.zeros(6)
        self._wrench = np.zeros(6)
        self._eye = np.eye(ARM_DOF)
        self._reg = 1e-6 * np.eye(6)
        self._damp = np.zeros((ARM_DOF, ARM_DOF))
        self._spring = np.zeros((ARM_DOF, ARM_DOF))
        self._spring_q0 = np.zeros(ARM_DOF)
        self._count = 0
        self._qpos = data.qpos[:ARM_DOF]
        self._qvel = data.qvel[:ARM_DOF]
        self._bias = data.qfrc_bias[:ARM_DOF]
        self._xpos = data.site_xpos[self.site_id]
        self._xmat = data.site_xmat[self.site_id]
        self.desired_pos = np.zeros(3)
        self.desired_quat = np.array([1.0, 0.0, 0.0, 0.0])
        self.null_target = np.zeros(ARM_DOF)
        self.set_gains(gains)

    def set_gains(self, gains: ImpedanceGains) -> None:
        self.gains = gains
        self._k = np.array([gains.k_trans] * 3 + [gains.k_rot] * 3)
        self._d = np.array([gains.d_trans] * 3 + [gains.d_rot] * 3)
        self._kq = np.array(gains.k_null, float)
        self._dq = np.array(gains.d_null, float)
        self._count = 0

    def pose_error(self) -> np.ndarray:
        """(6,) world-frame error desired - measured: position (m), rotation vector (rad)."""
        err = self._err
        np.subtract(self.desired_pos, self._xpos, out=err[:3])
        mujoco.mju_mat2Quat(self._quat, self._xmat)
        # mju_subQuat gives the error in the measured tool frame; rotate it to world.
        mujoco.mju_subQuat(self._err_rot, self.desired_quat, self._quat)
        mujoco.mju_rotVecQuat(err[3:], self._err_rot, self._quat)
        return err

    def compute(self) -> np.ndarray:
        """(7,) joint torques in Nm (before actuator clipping).

        tau = J^T K e - (J^T D J + N Dq) qdot + N Kq (q0 - q) + c, where the two matrices
        in brackets are refreshed with the projector (every ``projector_every`` steps)
        and J^T K e uses this step's Jacobian."""
        jf = self._jac_full
        mujoco.mj_jacSite(self.model, self.data, jf[:3], jf[3:], self.site_id)
        jac = self._jac
        np.copyto(jac, jf[:, :ARM_DOF])
        if self._count % self.projector_every == 0:
            jjt = jac @ jac.T + self._reg
            null = self._eye - jac.T @ np.linalg.solve(jjt, jac)
            self._damp = (jac.T * self._d) @ jac + null * self._dq
            self._spring = null * self._kq
            self._spring_q0 = self._spring @ self.null_target
        self._count += 1
        tau = jac.T @ np.multiply(self._k, self.pose_error(), out=self._wrench)
        tau += self._bias
        tau += self._spring_q0
        tau -= self._damp @ self._qvel
        tau -= self._spring @ self._qpos
        return tau
