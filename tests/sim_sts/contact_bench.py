"""The contact bench: a fixed object in front of the twin's STS finger, pressed under impedance.

The twin's scene gets one extra fixed geom (a sphere like the glass knob, or a flat
plate) just beyond the membrane of the arm's start pose (``sim.start_pose.Q_SEED``); the
arm is :class:`sim.twin.Twin` with its Cartesian impedance controller, moved by
setting the carrot at tool-frame offsets from the start pose. A fixture of the STS
model's tests (nothing in the packages uses it): at rest the contact wrench equals K e.
(Not :mod:`backend.rig`, the owner of the robot: this is a fixture in the twin only.)
"""

from __future__ import annotations

from typing import Literal

import mujoco
import numpy as np

from sim import scene
from sim.start_pose import Q_SEED
from sim.transforms import compose_tool_delta
from sim.twin import Twin, TwinConfig

ObjectKind = Literal["sphere", "plate"]
OBJECT_GEOM = "calibration_object"
SPHERE_RADIUS = 0.018  # m, like the glass knob
PLATE_HALF = (0.03, 0.03, 0.005)  # m


def contact_bench_model(kind: ObjectKind = "sphere", gap: float = 0.001, friction: float = 1.0):
    """The twin's scene plus a fixed ``kind`` geom ``gap`` m beyond the start membrane.

    Returns (model, q_start (7,) rad).
    """
    if kind not in ("sphere", "plate"):
        raise ValueError(f"unknown calibration object {kind!r}; valid: 'sphere', 'plate'")
    base = scene.load_model()
    data = mujoco.MjData(base)
    data.qpos[:7] = Q_SEED
    mujoco.mj_forward(base, data)
    site = mujoco.mj_name2id(base, mujoco.mjtObj.mjOBJ_SITE, scene.TOOL_SITE)
    pos = data.site_xpos[site].copy()
    rot = data.site_xmat[site].reshape(3, 3).copy()
    spec = mujoco.MjSpec.from_file(str(scene.SCENE_XML))
    geom = spec.worldbody.add_geom()
    geom.name = OBJECT_GEOM
    geom.contype = 1
    geom.conaffinity = 2
    geom.friction = [friction, 0.004, 0.0001]
    geom.rgba = [0.75, 0.9, 0.95, 1.0]
    if kind == "sphere":
        geom.type = mujoco.mjtGeom.mjGEOM_SPHERE
        geom.size = [SPHERE_RADIUS, 0, 0]
        geom.pos = pos + rot[:, 2] * (SPHERE_RADIUS + gap)
    else:
        geom.type = mujoco.mjtGeom.mjGEOM_BOX
        geom.size = list(PLATE_HALF)
        geom.pos = pos + rot[:, 2] * (PLATE_HALF[2] + gap)
        quat = np.empty(4)
        mujoco.mju_mat2Quat(quat, rot.ravel())
        geom.quat = quat
    return spec.compile(), Q_SEED.copy()


class ContactBench:
    """The twin holding the finger at tool-frame offsets from its start pose.

    kind / gap / friction: see :func:`contact_bench_model`. ``twin`` is a :class:`sim.twin.Twin`.
    """

    def __init__(self, kind: ObjectKind = "sphere", gap: float = 0.001, friction: float = 1.0):
        model, q0 = contact_bench_model(kind, gap, friction)
        self.twin = Twin(TwinConfig(), model=model)
        self.twin.reset_to_joints(q0)
        self.start_pos, self.start_quat = self.twin.tool_pose()
        self.offset = np.zeros(6)

    @property
    def model(self) -> mujoco.MjModel:
        return self.twin.model

    @property
    def data(self) -> mujoco.MjData:
        return self.twin.data

    def move_to(self, offset: np.ndarray) -> None:
        """Carrot at the start pose composed with ``offset`` (6,): tool-frame m, rotvec rad."""
        self.offset = np.asarray(offset, float).copy()
        pos, quat = compose_tool_delta(self.start_pos, self.start_quat, self.offset)
        self.twin.set_desired_pose(pos, quat)

    def step(self, periods: int = 1) -> None:
        """Advance ``periods`` policy periods (0.1 s each)."""
        for _ in range(periods):
            self.twin.step_control()

    def k_e_tool(self) -> np.ndarray:
        """(6,) K e in the measured tool frame: the force (N) and torque (Nm) the arm's
        impedance pushes the finger with (at rest, minus the contact wrench on the pad)."""
        ctrl = self.twin.controller
        err = ctrl.pose_error().copy()
        rot = self.data.site_xmat[self.twin.tool_site].reshape(3, 3)
        k = np.array([ctrl.gains.k_trans] * 3 + [ctrl.gains.k_rot] * 3)
        return k * np.concatenate([rot.T @ err[:3], rot.T @ err[3:]])
