"""The sensor camera's view of the scene through MuJoCo's renderer.

The membrane geom is hidden (by hiding its geom group: a transparent geom would still
write depth and occlude what lies behind it), as are the robot's collision geoms and
all sites; shadows, reflections and the skybox are switched off for this render and
restored afterwards, because the renderer is shared with other cameras. Multisampling
is the model's ``visual/quality/offsamples`` (the twin's scene sets 0).
"""

from __future__ import annotations

import collections
import logging
import time

import mujoco
import numpy as np

from sim import frustum
from sim.sts.geometry import SensorGeometry

log = logging.getLogger(__name__)

#: a body that moved less than this (m; and rotation-matrix entries, ~rad) since the last
#: render is still: 20 um is under a tenth of a pixel anywhere the sensor camera looks
STILL = 2e-5
#: the same for a scene seen faintly (the tactile frame shows it at a few per cent,
#: blurred): 0.3 mm / 0.3 mrad moves it by about a pixel at the membrane's distance
FAINT_STILL = 3e-4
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
        self._pose: np.ndarray | None = None  # geom poses and looks of the buffer's frame
        #: GL renders done and skipped (nothing moved) since construction
        self.renders = 0
        self.reused = 0
        #: wall time of the latest GL renders (ms), for the sensor bench
        self.render_ms: collections.deque[float] = collections.deque(maxlen=1000)
        #: geoms the latest render skipped as outside the camera's view (sim.frustum)
        self.culled = 0

    def render(self, data: mujoco.MjData, still: float = STILL) -> np.ndarray:
        """(H, W, 3) uint8 RGB from the sensor camera (the buffer is reused per call).

        Renders only what changed: when no geom of the scene (the camera's body's
        included) moved, resized or changed colour by more than ``still`` (m, and rotation-matrix entries; default
        :data:`STILL`) since the frame in the buffer, that frame is returned as it is;
        the GL render is most of an STS frame's cost in software GL and a finger holding
        still sees the same scene. The tactile frame, where the scene shows only faintly
        through the lit membrane, passes a coarser ``still`` (:data:`FAINT_STILL`).
        """
        m = self.model
        pose = np.concatenate(
            (
                data.geom_xpos.ravel(),
                data.geom_xmat.ravel(),
                m.geom_rgba.ravel(),
                m.geom_size.ravel(),
            )
        )
        if (
            self._pose is not None
            and self._pose.shape == pose.shape
            and float(np.abs(pose - self._pose).max()) <= still
        ):
            self.reused += 1
            return self.buffer
        t0 = time.perf_counter()
        self._render(data)
        self.render_ms.append((time.perf_counter() - t0) * 1e3)
        self._pose = pose
        self.renders += 1
        return self.buffer

    def invalidate(self) -> None:
        """Render afresh next time (e.g. after a change to the model's looks)."""
        self._pose = None

    def _render(self, data: mujoco.MjData) -> None:
        r = self.renderer
        scene = r.scene
        saved = [scene.flags[f] for f in _OFF_FLAGS]
        for f in _OFF_FLAGS:
            scene.flags[f] = 0
        try:
            self.culled = frustum.update_scene(
                self.model, data, self.option, self.camera, scene, r.width, r.height
            )
            r.render(out=self.buffer)
        finally:
            for f, v in zip(_OFF_FLAGS, saved, strict=True):
                scene.flags[f] = v
