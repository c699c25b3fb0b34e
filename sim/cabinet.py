"""The cabinet's doors: geometry helpers and the self-closing hinge springs.

A door angle is 0 when closed and grows as the door opens toward the robot
(up to the hinge limit, 1.75 rad). The spring acts only in a region near closed,
like the cam of a self-closing cabinet hinge: torque -k (theta_r - theta) toward
closed for theta < theta_r, nothing beyond. A door let go inside that region
slams shut; one let go beyond it stays where it is (hinge friction).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np


@dataclass(frozen=True)
class Door:
    """One door. ``handle_geom`` is what the finger touches; ``face_local`` is the point
    of that geom the membrane presses on, and ``press_local`` the unit direction in the
    door frame along which the finger presses (toward the hinge, in the door plane)."""

    name: str
    joint: str
    body: str
    handle_geom: str
    face_local: tuple[float, float, float]
    press_local: tuple[float, float, float]
    friction: float


DOORS = {
    # flat plate handle: the finger presses, toward the hinge, the plate face that
    # looks toward the door's free edge
    "flat": Door(
        "flat",
        "hinge_flat",
        "door_flat",
        "flat_handle",
        (-0.0335, 0.353, 0.0),
        (0.0, -1.0, 0.0),
        0.8,
    ),
    # glass knob: the finger presses, toward the hinge, the side of the sphere that
    # looks toward the free edge
    "knob": Door(
        "knob", "hinge_knob", "door_knob", "glass_knob", (-0.057, 0.368, 0.0), (0.0, -1.0, 0.0), 1.0
    ),
}


@dataclass(frozen=True)
class HingeSpring:
    """Self-closing spring: ``stiffness`` Nm/rad acting for angles below ``region`` rad."""

    stiffness: float = 7.0  # identified, not measured: see sim.physics_domain
    region: float = 0.35


class DoorModel:
    """Reads door angles and applies the hinge springs; bound to one MjData."""

    def __init__(
        self, model: mujoco.MjModel, data: mujoco.MjData, spring: HingeSpring = HingeSpring()
    ) -> None:
        self.model = model
        self.data = data
        self.spring = spring
        self.qpos_adr = {}
        self.dof_adr = {}
        self.body_id = {}
        for key, door in DOORS.items():
            jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, door.joint)
            self.qpos_adr[key] = int(model.jnt_qposadr[jid])
            self.dof_adr[key] = int(model.jnt_dofadr[jid])
            self.body_id[key] = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, door.body)
        self._pairs = [(self.qpos_adr[k], self.dof_adr[k]) for k in DOORS]

    def lock(self, door: str, locked: bool) -> None:
        """Hold ``door`` shut (an equality constraint), e.g. to calibrate against its handle."""
        eq = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_EQUALITY, f"lock_{door}")
        self.data.eq_active[eq] = 1 if locked else 0
        if locked:
            self.set_angle(door, 0.0)

    def angle(self, door: str) -> float:
        return float(self.data.qpos[self.qpos_adr[door]])

    def speed(self, door: str) -> float:
        return float(self.data.qvel[self.dof_adr[door]])

    def set_angle(self, door: str, angle: float) -> None:
        self.data.qpos[self.qpos_adr[door]] = angle
        self.data.qvel[self.dof_adr[door]] = 0.0

    def apply_springs(self) -> None:
        """Write the spring torques into ``qfrc_applied`` (call before mj_step2)."""
        k, region = self.spring.stiffness, self.spring.region
        qpos, qfrc = self.data.qpos, self.data.qfrc_applied
        for qadr, dof in self._pairs:  # plain floats: this runs every physics step
            theta = qpos[qadr]
            qfrc[dof] = -k * (region - theta) if theta < region else 0.0

    def hinge_frame(self, door: str) -> tuple[np.ndarray, np.ndarray]:
        """World position and rotation of the door body (the hinge) now."""
        b = self.body_id[door]
        return self.data.xpos[b].copy(), self.data.xmat[b].reshape(3, 3).copy()

    def contact_point(self, door: str, angle: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """World contact point on the handle and the press direction, at ``angle``
        (default: the current angle), computed from the closed-door geometry."""
        d = DOORS[door]
        pos, rot = self.hinge_frame(door)
        if angle is not None:
            # rotate from the current angle to the requested one about the hinge axis
            jid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_JOINT, d.joint)
            axis_local = self.model.jnt_axis[jid]
            delta = angle - self.angle(door)
            quat = np.zeros(4)
            mujoco.mju_axisAngle2Quat(quat, rot @ axis_local, delta)
            mat = np.zeros(9)
            mujoco.mju_quat2Mat(mat, quat)
            rot = mat.reshape(3, 3) @ rot
        point = pos + rot @ np.array(d.face_local)
        press = rot @ np.array(d.press_local)
        return point, press
