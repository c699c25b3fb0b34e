"""The STS sensor's fixed geometry: names resolved to ids, pinhole intrinsics, frames.

Frames: the *tool frame* (site ``tool`` at the membrane surface, +z out of the
membrane, +x along image columns, +y along image rows) and MuJoCo's camera frame
(x right, y up, looking along -z). Pixel coordinates are (u, v) with u to the right,
v down, origin at the centre of the top-left pixel. The camera's focal length comes
from ``model.cam_fovy`` and the image height (square pixels, principal point at the
image centre), exactly as MuJoCo's renderer draws it.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import mujoco
import numpy as np

from sim.configs import ConfigError
from sim.sts.config import StsSimConfig

log = logging.getLogger(__name__)


def _id(model: mujoco.MjModel, kind: mujoco.mjtObj, name: str, what: str) -> int:
    i = mujoco.mj_name2id(model, kind, name)
    if i < 0:
        raise ConfigError(f"the model has no {what} named {name!r}; the STS needs it")
    return int(i)


def _pose_in_body(pos: np.ndarray, quat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    mat = np.empty(9)
    mujoco.mju_quat2Mat(mat, np.asarray(quat, float))
    return np.asarray(pos, float).copy(), mat.reshape(3, 3)


@dataclass
class SensorGeometry:
    """Ids and fixed transforms of one STS in a model.

    ``cam_in_tool_pos`` (3,) m and ``cam_in_tool_rot`` (3, 3) (columns = camera
    axes in the tool frame); ``focal_px``, ``cx``, ``cy`` pinhole intrinsics;
    ``standoff_m`` the camera-to-membrane distance along the optical axis.
    """

    camera_id: int
    site_id: int
    membrane_id: int
    pad_body_id: int
    robot_root_id: int
    focal_px: float
    cx: float
    cy: float
    cam_in_tool_pos: np.ndarray
    cam_in_tool_rot: np.ndarray
    standoff_m: float

    @classmethod
    def from_model(cls, model: mujoco.MjModel, config: StsSimConfig) -> SensorGeometry:
        cam = _id(model, mujoco.mjtObj.mjOBJ_CAMERA, config.camera, "camera")
        site = _id(model, mujoco.mjtObj.mjOBJ_SITE, config.tool_site, "site")
        membrane = _id(model, mujoco.mjtObj.mjOBJ_GEOM, config.membrane_geom, "geom")
        if model.cam_bodyid[cam] != model.site_bodyid[site]:
            raise ConfigError(
                f"camera {config.camera!r} and site {config.tool_site!r} must be on the same "
                "body (the STS housing) so that the camera is fixed in the tool frame"
            )
        c_pos, c_rot = _pose_in_body(model.cam_pos[cam], model.cam_quat[cam])
        s_pos, s_rot = _pose_in_body(model.site_pos[site], model.site_quat[site])
        rot = s_rot.T @ c_rot
        pos = s_rot.T @ (c_pos - s_pos)
        focal = 0.5 * config.height / math.tan(math.radians(float(model.cam_fovy[cam])) / 2)
        # optical axis (-z of the camera) must look out through the membrane (+z tool)
        axis = -rot[:, 2]
        if axis[2] < 0.9:
            raise ConfigError(
                f"camera {config.camera!r} must look out along the tool's +z axis "
                f"(its optical axis in the tool frame is {np.round(axis, 3).tolist()})"
            )
        standoff = float(-pos[2] / axis[2])
        if standoff <= 0:
            raise ConfigError(f"camera {config.camera!r} must sit behind the membrane (tool z < 0)")
        pad = int(model.geom_bodyid[membrane])
        return cls(
            camera_id=cam,
            site_id=site,
            membrane_id=membrane,
            pad_body_id=pad,
            robot_root_id=int(model.body_rootid[pad]),
            focal_px=focal,
            cx=(config.width - 1) / 2.0,
            cy=(config.height - 1) / 2.0,
            cam_in_tool_pos=pos,
            cam_in_tool_rot=rot,
            standoff_m=standoff,
        )

    def project(self, points_tool: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pixels (N, 2) of tool-frame points (N, 3) m, and their depths (N,) m from the camera."""
        rel = (np.asarray(points_tool, float) - self.cam_in_tool_pos) @ self.cam_in_tool_rot
        depth = -rel[:, 2]
        u = self.cx + self.focal_px * rel[:, 0] / depth
        v = self.cy - self.focal_px * rel[:, 1] / depth
        return np.column_stack((u, v)), depth

    def rays_tool(self, pixels: np.ndarray) -> np.ndarray:
        """(N, 3) unit directions in the tool frame of the camera rays through pixels (N, 2)."""
        pixels = np.asarray(pixels, float)
        cam = np.column_stack(
            (
                (pixels[:, 0] - self.cx) / self.focal_px,
                -(pixels[:, 1] - self.cy) / self.focal_px,
                -np.ones(len(pixels)),
            )
        )
        vec = cam @ self.cam_in_tool_rot.T
        return vec / np.linalg.norm(vec, axis=1, keepdims=True)

    def unproject_to_membrane(self, pixels: np.ndarray) -> np.ndarray:
        """(N, 3) tool-frame points on the rest membrane plane (z = 0) seen at pixels (N, 2)."""
        vec = self.rays_tool(pixels)
        t = -self.cam_in_tool_pos[2] / vec[:, 2]
        return self.cam_in_tool_pos + t[:, None] * vec

    def robot_groups(self, model: mujoco.MjModel) -> set[int]:
        """Geom groups used by the robot (the tree that holds the STS)."""
        robot = model.body_rootid[model.geom_bodyid] == self.robot_root_id
        return {int(g) for g in model.geom_group[robot]}

    def ray_geomgroup(self, model: mujoco.MjModel) -> np.ndarray:
        """(6,) uint8 geom-group mask for rays: every group but the robot's own."""
        mask = np.ones(6, np.uint8)
        for g in self.robot_groups(model):
            if 0 <= g < 6:
                mask[g] = 0
        robot = model.body_rootid[model.geom_bodyid] == self.robot_root_id
        hidden = ~robot & (mask[np.clip(model.geom_group, 0, 5)] == 0)
        if hidden.any():
            log.warning(
                "%d scene geoms share a geom group with the robot and are invisible to the "
                "STS rays (contact shape falls back to a round indenter for them)",
                int(hidden.sum()),
            )
        return mask
