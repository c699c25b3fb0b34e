"""The wrench the environment puts on the STS membrane, from MuJoCo's contacts.

This is the twin's ground truth of touch (never a policy input): what the finger feels,
in the tool frame, summed over every contact of the membrane geom with something that is
not the robot itself.
"""

from __future__ import annotations

from collections.abc import Collection

import mujoco
import numpy as np

from sim.transforms import cross3


def membrane_wrench(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    tool_site: int,
    membrane: int,
    robot_geoms: Collection[int],
    geoms: Collection[int] | None = None,
) -> tuple[bool, np.ndarray]:
    """(in contact, (6,) wrench) exerted on geom ``membrane`` by the environment (or by
    ``geoms`` only; contacts with ``robot_geoms`` never count), in the frame of site
    ``tool_site``: force N, torque Nm about the site's origin."""
    rot = data.site_xmat[tool_site].reshape(3, 3)
    origin = data.site_xpos[tool_site]
    force = np.zeros(3)
    torque = np.zeros(3)
    touching = False
    f6 = np.zeros(6)
    for i in range(data.ncon):
        con = data.contact[i]
        g1, g2 = int(con.geom1), int(con.geom2)
        if membrane not in (g1, g2):
            continue
        other = g2 if g1 == membrane else g1
        if other in robot_geoms or (geoms is not None and other not in geoms):
            continue
        mujoco.mj_contactForce(model, data, i, f6)
        frame = con.frame.reshape(3, 3)
        # force on geom2 is +frame^T f; the membrane gets its own sign
        sign = 1.0 if g2 == membrane else -1.0
        fw = sign * (frame.T @ f6[:3])
        tw = sign * (frame.T @ f6[3:])
        force += fw
        torque += cross3(con.pos - origin, fw) + tw
        touching = touching or f6[0] > 1e-6
    return touching, np.concatenate([rot.T @ force, rot.T @ torque])
