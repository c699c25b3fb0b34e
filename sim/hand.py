"""The teacher's hand on the twin's wrist: a constant push, or a spring-damper pulling
the tool toward a target pose (how a person moves a compliant arm in kinesthetic
teaching; the scripted demonstrator and the browser's hand handle both use it).

The wrench goes on the hand body through ``xfrc_applied`` (world frame), never on the
finger, so the STS feels only the environment.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from sim.errors import ActionError
from sim.transforms import mat_to_quat, quat_error_local, quat_normalize


@dataclass(frozen=True)
class HandGains:
    """Spring-damper of the hand: N/m, N s/m, Nm/rad, Nm s/rad."""

    stiffness: float
    damping: float
    rot_stiffness: float
    rot_damping: float


class HandSpring:
    """What the hand does to the wrist body ``hand_body``; :meth:`apply` once per physics
    step writes it into ``data.xfrc_applied``."""

    def __init__(
        self, data: mujoco.MjData, hand_body: int, tool_site: int, gains: HandGains
    ) -> None:
        self.data = data
        self.hand_body = hand_body
        self.tool_site = tool_site
        self.gains = gains
        self.wrench = np.zeros(6)  # constant push: force (3,) N, torque (3,) Nm, world
        self.target: tuple[np.ndarray, np.ndarray] | None = None
        self._idle = False  # nothing to write: the last step already cleared the push

    def clear(self) -> None:
        self.wrench[:] = 0.0
        self.target = None
        self._idle = False

    def set_force(self, force: np.ndarray, torque: np.ndarray | None = None) -> None:
        """A constant push on the wrist: force (3,) N and torque (3,) Nm, world."""
        w = np.concatenate(
            [np.asarray(force, float), np.zeros(3) if torque is None else np.asarray(torque, float)]
        )
        if w.shape != (6,) or not np.all(np.isfinite(w)):
            raise ActionError("hand force must be 3 finite values in N (and torque 3 in Nm)")
        self.wrench[:] = w
        self._idle = False

    def set_target(self, pos: np.ndarray | None, quat: np.ndarray | None = None) -> None:
        """Pull the tool toward ``pos`` (3,) m, world, and ``quat`` (4,) wxyz (None: the
        tool's orientation now); ``pos`` None lets go."""
        if pos is None:
            self.target = None
            self._idle = False  # clear the last spring force on the next step
            return
        p = np.asarray(pos, float)
        q = self._tool_quat() if quat is None else quat_normalize(np.asarray(quat, float))
        if p.shape != (3,) or not np.all(np.isfinite(p)) or not np.all(np.isfinite(q)):
            raise ActionError("hand target must be a finite position (3,) in m and quaternion (4,)")
        self.target = (p, q)
        self._idle = False

    def _tool_quat(self) -> np.ndarray:
        return mat_to_quat(self.data.site_xmat[self.tool_site])

    def apply(self, model: mujoco.MjModel) -> None:
        data = self.data
        xfrc = data.xfrc_applied[self.hand_body]
        if self.target is None:
            if self._idle:
                return
            xfrc[:] = self.wrench
            self._idle = not self.wrench.any()
            return
        xfrc[:] = self.wrench
        g = self.gains
        pos = data.site_xpos[self.tool_site]
        rot = data.site_xmat[self.tool_site].reshape(3, 3)
        vel = np.zeros(6)
        mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_SITE, self.tool_site, vel, 0)
        target_pos, target_quat = self.target
        err_rot = rot @ quat_error_local(target_quat, self._tool_quat())
        xfrc[:3] += g.stiffness * (target_pos - pos) - g.damping * vel[3:]
        xfrc[3:] += g.rot_stiffness * err_rot - g.rot_damping * vel[:3]
