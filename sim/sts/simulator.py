"""The simulated STS: a MuJoCo state in, a (height, width, 3) uint8 RGB frame out.

Tactile mode (LEDs on) draws the lit membrane and its dot grid displaced by the
contact (:mod:`sim.sts.deformation`), with the scene showing faintly; visual mode
(LEDs off) renders the scene from the sensor camera with the membrane hidden and
composites the membrane's tint and faint dots. Dots move with the force the object
exerts on the pad (tool frame): image +x = tool +x, image +y (down) = tool +y, so
the processed F~x, F~y have the sign of that force's x, y; F~z grows with the
pressing force; tau~z has the sign of its torque about tool +z (from +x toward +y).

Only the thread that owns ``model``, ``data`` and the renderer may call it.
"""

from __future__ import annotations

import collections
from typing import Any

import cv2
import mujoco
import numpy as np

from sim.configs import ConfigError
from sim.sts.config import StsSimConfig, check_mode
from sim.sts.deformation import Deformation, DeformationModel
from sim.sts.drawing import FrameDrawer
from sim.sts.forces import PadSprings, PadWrench, contact_wrench
from sim.sts.geometry import SensorGeometry
from sim.sts.scene_view import FAINT_STILL, SceneView, blurred_scale


class StsSimulator:
    """One simulated STS finger in ``model``.

    model: a model holding the STS (camera, tool site, membrane geom, pad joints).
    renderer: the process's ``mujoco.Renderer`` of size (config.height, config.width),
        or None: tactile frames only (without the faint scene), visual mode refused.
    config: sensor settings (defaults: the twin's 212 x 120 sensor).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        renderer: mujoco.Renderer | None,
        config: StsSimConfig | None = None,
    ):
        self.config = c = config or StsSimConfig()
        if renderer is not None and (renderer.height, renderer.width) != (c.height, c.width):
            raise ConfigError(
                f"renderer is {renderer.width}x{renderer.height} but the STS config wants "
                f"{c.width}x{c.height}; make mujoco.Renderer(model, {c.height}, {c.width})"
            )
        self.model = model
        if c.camera_fovy_deg is not None:
            # the preset's camera, on the compiled model (the XML keeps its default): the
            # geometry below and the scene render both read model.cam_fovy
            cam = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, c.camera)
            if cam < 0:
                raise ConfigError(f"the model has no camera named {c.camera!r}; the STS needs it")
            model.cam_fovy[cam] = c.camera_fovy_deg
        self.geometry = SensorGeometry.from_model(model, c)
        self.springs = PadSprings(model)
        k = self.springs.stiffness
        stiffness = (
            c.shear_stiffness if c.shear_stiffness is not None else float(0.5 * (k[0] + k[1])),
            c.twist_stiffness if c.twist_stiffness is not None else float(k[3]),
        )
        if min(stiffness) <= 0:
            raise ConfigError(
                "the pad joints have no spring stiffness; set shear_stiffness and "
                "twist_stiffness in the STS config"
            )
        self.deformation_model = DeformationModel(model, self.geometry, c, stiffness)
        self.drawer = FrameDrawer(c)
        self.view = None if renderer is None else SceneView(model, renderer, self.geometry)
        self._requested: collections.deque[str] = collections.deque(
            maxlen=c.mode_latency_frames + 1
        )
        self._last: dict[str, Any] = {}
        #: a blurred faint tactile scene as drawn (full size) and the view's render count
        #: it was made from: a still scene is not blurred again
        self._faint: tuple[int, np.ndarray] | None = None

    @property
    def dots_rest_px(self) -> np.ndarray:
        """(N, 2) px dot positions at rest (row-major: dot_rows rows of dot_cols)."""
        return self.deformation_model.dots_rest_px.copy()

    def reset(self, seed: int = 0) -> None:
        """Start an episode: forget the mode history (the next frame shows the mode it is
        asked for) and restart the image noise from ``seed``, so that what the sensor
        shows depends on the episode's seed alone, not on the frames drawn before."""
        self._requested.clear()
        self._last = {}
        self.drawer.reseed(seed)

    def wrench(self, data: mujoco.MjData) -> PadWrench:
        """The wrench on the pad used for the image (tool frame; see sim.sts.forces)."""
        w = contact_wrench(self.model, data, self.geometry)
        if self.config.force_source == "pad":
            pad = self.springs.wrench(data, w.friction or 1.0)
            return PadWrench(
                pad.force, pad.torque_z, pad.torque_z, w.centre, w.friction or 1.0, w.n_contacts
            )
        return w

    def deform(self, data: mujoco.MjData) -> tuple[PadWrench, Deformation]:
        """The forces and membrane deformation for ``data`` (kinematics must be current)."""
        w = self.wrench(data)
        return w, self.deformation_model.solve(data, w)

    def render(self, data: mujoco.MjData, mode: str) -> np.ndarray:
        """(height, width, 3) uint8 RGB frame with the LEDs as ``mode`` asks.

        mode: "visual" or "tactile". With ``mode_latency_frames`` = n the frame shows
        the mode asked for n calls earlier (the first frames show the first mode).
        """
        check_mode(mode)
        if not self._requested:
            self._requested.extend([mode] * self._requested.maxlen)  # type: ignore[operator]
        self._requested.append(mode)
        shown = self._requested[0]
        wrench, deform = self.deform(data)
        c = self.config
        if shown == "tactile":
            use_scene = self.view is not None and c.tactile_scene_alpha > 0
            scene = self._faint_scene(data) if use_scene else None
            img = self.drawer.tactile(
                deform.dots_px, deform.dots_radius_px, scene, deform.indentation
            )
        else:
            if self.view is None:
                raise ConfigError(
                    "this STS simulator has no renderer, so it draws tactile frames only; "
                    "give it the process's mujoco.Renderer for visual mode"
                )
            scene = self.view.render(data)
            img = self.drawer.visual(scene, deform.dots_px, deform.dots_radius_px)
        self._last = {"mode": shown, "requested_mode": mode, "wrench": wrench, "deform": deform}
        return img

    def _faint_scene(self, data: mujoco.MjData) -> np.ndarray:
        """The scene as the tactile frame shows it: re-rendered only once it has moved
        (:data:`FAINT_STILL`: it shows at a few per cent), blurred by
        ``tactile_scene_blur_px``; a blurred one is rendered and blurred at the lower
        resolution :func:`blurred_scale` allows and scaled up."""
        view = self.view
        assert view is not None
        c = self.config
        sigma = c.tactile_scene_blur_px
        scale = blurred_scale(sigma)
        raw = view.render(data, FAINT_STILL, scale)
        if not sigma > 0:
            return raw  # sharp and full size: the view's frame is the faint scene
        if self._faint is not None and self._faint[0] == view.renders:
            return self._faint[1]  # the same render as last time: the same faint scene
        img = cv2.GaussianBlur(raw, (0, 0), sigma * raw.shape[1] / c.width)
        if img.shape[:2] != (c.height, c.width):
            img = cv2.resize(img, (c.width, c.height), interpolation=cv2.INTER_LINEAR)
        self._faint = (view.renders, img)
        return img

    def ground_truth(self) -> dict[str, Any]:
        """What made the last frame (empty before the first render).

        mode / requested_mode: the mode shown and the one asked for.
        normal_force N (>= 0), shear_force (2,) N, torque_z Nm (about the contact
        centre), torque_z_tool Nm (about the tool origin), force (3,) N: the wrench
        on the pad, tool frame; friction: the contact pair's sliding coefficient;
        slipping: shear at the friction limit mu F_n; saturated: a bound of the gel
        model acted (saturation names which: "force", "indentation", "shear", "twist";
        see sim.sts.deformation); shear_used (2,) N after the cap;
        twist_rad: stuck-patch twist; contact_centre (3,) m tool frame.
        gap, indentation (ray_rows, ray_cols) m, footprint (bool, same shape): the
        ray grid's object distance beyond the rest membrane, the indentation and the
        contact footprint; indentation_depth m (max).
        dots_rest_px, dots_px (N, 2) px; dots_displacement_m (N, 3) tool frame
        (z < 0: toward the camera).
        """
        if not self._last:
            return {}
        w: PadWrench = self._last["wrench"]
        d: Deformation = self._last["deform"]
        rest = self.deformation_model.dots_rest
        disp = d.dots_m.copy()
        disp[:, :2] -= rest
        return {
            "mode": self._last["mode"],
            "requested_mode": self._last["requested_mode"],
            "normal_force": w.normal,
            "shear_force": w.shear.copy(),
            "force": w.force.copy(),
            "torque_z": w.torque_z,
            "torque_z_tool": w.torque_z_tool,
            "friction": w.friction,
            "n_contacts": w.n_contacts,
            "slipping": d.slipping,
            "saturated": bool(d.saturated),
            "saturation": list(d.saturated),
            "shear_used": d.shear_used.copy(),
            "twist_rad": d.twist_rad,
            "contact_centre": d.centre.copy(),
            "gap": d.gap.copy(),
            "indentation": d.indentation.copy(),
            "footprint": d.footprint.copy(),
            "indentation_depth": d.depth,
            "dots_rest_px": self.deformation_model.dots_rest_px.copy(),
            "dots_px": d.dots_px.copy(),
            "dots_displacement_m": disp,
        }
