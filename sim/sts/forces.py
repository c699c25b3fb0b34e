"""Forces the membrane feels, read from the MuJoCo state.

Everything is in the tool frame and is the wrench the touched object exerts *on the
pad*: ``force`` (3,) N (pressing the membrane gives force z < 0), ``torque_z`` Nm
about the tool z axis through the contact centre (``torque_z_tool`` about the tool
origin), ``normal`` = -force z >= 0 the pressing force, ``shear`` = force xy.
At rest these equal the impedance controller's K e (rotated into the tool frame,
with the opposite sign: the arm pushes the object, the object pushes the pad).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from sim.scene import PAD_JOINTS
from sim.sts.geometry import SensorGeometry
from sim.transforms import cross3


@dataclass(frozen=True)
class PadWrench:
    """The contact wrench on the pad, tool frame (see module docstring)."""

    force: np.ndarray
    torque_z: float
    torque_z_tool: float
    centre: np.ndarray
    friction: float
    n_contacts: int

    @property
    def normal(self) -> float:
        return max(0.0, -float(self.force[2]))

    @property
    def shear(self) -> np.ndarray:
        return self.force[:2]


def _tool_frame(data: mujoco.MjData, geo: SensorGeometry) -> tuple[np.ndarray, np.ndarray]:
    return data.site_xpos[geo.site_id], data.site_xmat[geo.site_id].reshape(3, 3)


def contact_wrench(model: mujoco.MjModel, data: mujoco.MjData, geo: SensorGeometry) -> PadWrench:
    """Sum ``mj_contactForce`` over the active contacts that involve the membrane geom.

    The contact centre (tool frame, m) is the normal-force-weighted mean contact point;
    ``friction`` the largest sliding coefficient among those contacts (0 if none).
    """
    ncon = data.ncon
    force = np.zeros(3)
    torque = np.zeros(3)
    if ncon == 0:
        return PadWrench(force, 0.0, 0.0, np.zeros(3), 0.0, 0)
    geoms = data.contact.geom[:ncon]
    mine = np.flatnonzero((geoms[:, 0] == geo.membrane_id) | (geoms[:, 1] == geo.membrane_id))
    if len(mine) == 0:
        return PadWrench(force, 0.0, 0.0, np.zeros(3), 0.0, 0)
    tpos, trot = _tool_frame(data, geo)
    f6 = np.zeros(6)
    forces, points, normals = [], [], []
    mu = 0.0
    efc = data.contact.efc_address[:ncon]
    for i in mine:
        if efc[i] < 0:  # excluded or beyond margin: no constraint force
            continue
        mujoco.mj_contactForce(model, data, int(i), f6)
        frame = data.contact.frame[i].reshape(3, 3)
        # f6 is in the contact frame and acts on geom2; the membrane gets -f6 as geom1
        sign = 1.0 if geoms[i, 1] == geo.membrane_id else -1.0
        f_world = sign * (frame.T @ f6[:3])
        t_world = sign * (frame.T @ f6[3:6])
        p_tool = trot.T @ (data.contact.pos[i] - tpos)
        f_tool = trot.T @ f_world
        forces.append(f_tool)
        points.append(p_tool)
        normals.append(max(0.0, -f_tool[2]))
        force += f_tool
        torque += trot.T @ t_world + cross3(p_tool, f_tool)
        mu = max(mu, float(data.contact.friction[i][0]))
    if not forces:
        return PadWrench(force, 0.0, 0.0, np.zeros(3), 0.0, 0)
    w = np.asarray(normals)
    pts = np.asarray(points)
    centre = (w[:, None] * pts).sum(0) / w.sum() if w.sum() > 1e-12 else pts.mean(0)
    centre[2] = 0.0
    tz_centre = float(torque[2] - (centre[0] * force[1] - centre[1] * force[0]))
    return PadWrench(force, tz_centre, float(torque[2]), centre, mu, len(forces))


class PadSprings:
    """The pad joints' spring forces: the gel's lumped normal, shear and twist springs."""

    NAMES = PAD_JOINTS

    def __init__(self, model: mujoco.MjModel):
        ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n) for n in self.NAMES]
        if min(ids) < 0:
            missing = [n for n, i in zip(self.NAMES, ids, strict=True) if i < 0]
            raise ValueError(f"the model lacks the STS pad joints {missing}")
        self.qpos_adr = np.array([model.jnt_qposadr[i] for i in ids])
        self.stiffness = np.array([float(model.jnt_stiffness[i]) for i in ids])
        self.springref = np.array([float(model.qpos_spring[a]) for a in self.qpos_adr])

    def displacement(self, data: mujoco.MjData) -> np.ndarray:
        """(4,) pad x, y, z (m; z < 0 compressed) and twist (rad) from the spring reference."""
        return data.qpos[self.qpos_adr] - self.springref

    def wrench(self, data: mujoco.MjData, friction: float = 1.0) -> PadWrench:
        """The force that holds the pad where it is (spring balance), as a PadWrench."""
        k = self.stiffness * self.displacement(data)
        force = np.array([k[0], k[1], k[2]])
        n = 1 if force[2] < 0 else 0
        return PadWrench(force, float(k[3]), float(k[3]), np.zeros(3), friction, n)
