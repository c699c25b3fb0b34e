"""The sensor camera's view of the scene through MuJoCo's renderer.

The membrane geom is hidden (by hiding its geom group: a transparent geom would still
write depth and occlude what lies behind it), as are the robot's collision geoms and
all sites; shadows, reflections and the skybox are switched off for this render and
restored afterwards, because the renderer is shared with other cameras. Multisampling
is the model's ``visual/quality/offsamples`` (the twin's scene sets 0).
"""

from __future__ import annotations

import logging

import mujoco
import numpy as np

from sim.sts.geometry import SensorGeometry

log = logging.getLogger(__name__)

_OFF_FLAGS = (
    mujoco.mjtRndFlag.mjRND_SHADOW,
    mujoco.mjtRndFlag.mjRND_REFLECTION,
    mujoco.mjtRndFlag.mjRND_SKYBOX,
)


class SceneView:
    """Renders camera ``geo.camera_id`` into a reusable (H, W, 3) uint8 buffer."""

    def __init__(self, model: mujoco.MjModel, renderer: mujoco.Renderer, geo: SensorGeometry):
        self.model = model
        self.renderer = renderer
        self.camera = mujoco.MjvCamera()
        self.camera.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self.camera.fixedcamid = geo.camera_id
        self.option = mujoco.MjvOption()
        membrane_group = int(model.geom_group[geo.membrane_id])
        robot = model.body_rootid[model.geom_bodyid] == geo.robot_root_id
        self.option.geomgroup[:] = 1
        if 0 <= membrane_group < 6:
            self.option.geomgroup[membrane_group] = 0
            shared = np.flatnonzero(~robot & (model.geom_group == membrane_group))
            if len(shared):
                log.warning(
                    "%d scene geoms share the membrane's geom group %d and are hidden from "
                    "the STS camera too",
                    len(shared),
                    membrane_group,
                )
        for g in range(6):  # the robot's collision shapes (hidden groups) stay hidden
            if g != membrane_group and g >= 3:
                self.option.geomgroup[g] = 0
        self.option.sitegroup[:] = 0
        self.buffer = np.zeros((renderer.height, renderer.width, 3), np.uint8)

    def render(self, data: mujoco.MjData) -> np.ndarray:
        """(H, W, 3) uint8 RGB from the sensor camera (the buffer is reused per call)."""
        r = self.renderer
        scene = r.scene
        saved = [scene.flags[f] for f in _OFF_FLAGS]
        for f in _OFF_FLAGS:
            scene.flags[f] = 0
        try:
            mujoco.mjv_updateScene(
                self.model, data, self.option, None, self.camera,
                mujoco.mjtCatBit.mjCAT_ALL, scene,
            )  # fmt: skip
            r.render(out=self.buffer)
        finally:
            for f, v in zip(_OFF_FLAGS, saved, strict=True):
                scene.flags[f] = v
        return self.buffer
