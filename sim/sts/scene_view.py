"""The sensor camera's view of the scene through MuJoCo's renderer.

The membrane geom is hidden (by hiding its geom group: a transparent geom would still
write depth and occlude what lies behind it), as are the robot's collision geoms and
all sites; shadows, reflections and the skybox are switched off for this render and
restored afterwards, because the renderer is shared with other cameras. Multisampling
is the model's ``visual/quality/offsamples`` (the twin's scene sets 0).
"""

from __future__ import annotations

import collections
import contextlib
import logging
import math
import time
from collections.abc import Iterator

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
#: low-resolution pixels per sigma of a blurred scene's Gaussian (see :func:`blurred_scale`)
PX_PER_SIGMA = 2.0
_OFF_FLAGS = (
    mujoco.mjtRndFlag.mjRND_SHADOW,
    mujoco.mjtRndFlag.mjRND_REFLECTION,
    mujoco.mjtRndFlag.mjRND_SKYBOX,
)


def blurred_scale(sigma_px: float) -> float:
    """The resolution (a fraction of the full image's) at which a scene that will be
    blurred by a Gaussian of ``sigma_px`` full-resolution px can be rendered, blurred
    and scaled back up without a visible difference: :data:`PX_PER_SIGMA` low-resolution
    px per sigma, at most full resolution (1 for a sharp scene). The real-matched
    optics' faint tactile scene (sigma 4 px) renders at half resolution: measured on a
    twin frame, the composite tactile frame then differs from the full-resolution one
    by at most 0.6 grey levels (the image noise is 1.5), and the render, blur and
    upscale take a third less time."""
    if not sigma_px > 0:
        return 1.0
    return min(1.0, PX_PER_SIGMA / float(sigma_px))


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
        self._small: dict[tuple[int, int], np.ndarray] = {}  # low-resolution buffers
        self._pose: np.ndarray | None = None  # geom poses and looks of the buffer's frame
        self._size = (renderer.width, renderer.height)  # the size the last frame has
        #: GL renders done and skipped (nothing moved) since construction
        self.renders = 0
        self.reused = 0
        #: wall time of the latest GL renders (ms), for the sensor bench
        self.render_ms: collections.deque[float] = collections.deque(maxlen=1000)
        #: geoms the latest render skipped as outside the camera's view (sim.frustum)
        self.culled = 0

    def size(self, scale: float = 1.0) -> tuple[int, int]:
        """(width, height) px of a render at ``scale`` of the full resolution."""
        r = self.renderer
        if scale >= 1.0:
            return r.width, r.height
        return max(1, math.ceil(r.width * scale)), max(1, math.ceil(r.height * scale))

    def render(self, data: mujoco.MjData, still: float = STILL, scale: float = 1.0) -> np.ndarray:
        """(H, W, 3) uint8 RGB from the sensor camera (the buffer is reused per call).

        ``scale`` < 1 renders at that fraction of the resolution (:meth:`size`), into the
        corner of the GL buffer, for a scene that will be blurred anyway
        (:func:`blurred_scale`); 1 gives the full-resolution frame.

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
        size = self.size(scale)
        full = size == (self.renderer.width, self.renderer.height)
        if (
            self._pose is not None
            and self._size == size
            and self._pose.shape == pose.shape
            and float(np.abs(pose - self._pose).max()) <= still
        ):
            self.reused += 1
            return self.buffer if full else self._small[size]
        t0 = time.perf_counter()
        out = self._render(data) if full else self._render_small(data, size)
        self.render_ms.append((time.perf_counter() - t0) * 1e3)
        self._pose = pose
        self._size = size
        self.renders += 1
        return out

    def invalidate(self) -> None:
        """Render afresh next time (e.g. after a change to the model's looks)."""
        self._pose = None

    def _render(self, data: mujoco.MjData) -> np.ndarray:
        r = self.renderer
        with self._flags_off():
            self.culled = frustum.update_scene(
                self.model, data, self.option, self.camera, r.scene, r.width, r.height
            )
            r.render(out=self.buffer)
        return self.buffer

    def _render_small(self, data: mujoco.MjData, size: tuple[int, int]) -> np.ndarray:
        """Render into the bottom-left ``size`` of the renderer's offscreen buffer (the
        renderer's own ``render`` always reads the whole buffer) and read that back."""
        r = self.renderer
        w, h = size
        buf = self._small.get(size)
        if buf is None:
            buf = self._small[size] = np.zeros((h, w, 3), np.uint8)
        rect = mujoco.MjrRect(0, 0, w, h)
        with self._flags_off():
            self.culled = frustum.update_scene(
                self.model, data, self.option, self.camera, r.scene, w, h
            )
            gl = getattr(r, "_gl_context", None)
            if gl is not None:
                gl.make_current()
            ctx = r._mjr_context
            mujoco.mjr_render(rect, r.scene, ctx)
            mujoco.mjr_readPixels(buf, None, rect, ctx)
        if gl is not None:  # as the renderer's own: EGL's rows run bottom to top
            buf[:] = buf[::-1]
        return buf

    @contextlib.contextmanager
    def _flags_off(self) -> Iterator[None]:
        scene = self.renderer.scene
        saved = [scene.flags[f] for f in _OFF_FLAGS]
        for f in _OFF_FLAGS:
            scene.flags[f] = 0
        try:
            yield
        finally:
            for f, v in zip(_OFF_FLAGS, saved, strict=True):
                scene.flags[f] = v
