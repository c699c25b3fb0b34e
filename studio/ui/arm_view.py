"""The 3-D view: the Panda, the STS finger and the cabinet, posed from each snapshot.

The UI loads its own copy of the twin's MJCF (a kinematics-only model: it never steps
physics and is not the rig's simulator). Each tick it sets the arm joints from the
snapshot (``q``, rad) and the task door's hinge from the twin's ground truth
(``door_angle``, rad), runs forward kinematics and moves one viser frame per body; the
visual geoms (boxes, spheres, capsules, cylinders) are children of their body's frame, so
only bodies move. Frames: viser's world is the robot base frame (m), quaternions wxyz.
Also shown: the measured tool frame and the desired ("carrot") frame.
"""

from __future__ import annotations

import logging
from typing import Any

import numpy as np

log = logging.getLogger(__name__)

_BOX, _SPHERE, _CAPSULE, _CYLINDER, _PLANE, _ELLIPSOID = 6, 2, 3, 5, 0, 4
_VISUAL_GROUP = 2
_ROOT = "/twin"


def _rgb(rgba: np.ndarray) -> tuple[int, int, int]:
    return tuple(int(255 * c) for c in rgba[:3])  # type: ignore[return-value]


class ArmView:
    """Scene nodes under ``/twin`` on ``scene`` (a viser SceneApi)."""

    def __init__(self, scene: Any) -> None:
        import mujoco

        from sim import scene as sim_scene
        from sim.cabinet import DOORS

        self._mj = mujoco
        self.model = sim_scene.load_model()
        self.data = mujoco.MjData(self.model)
        m = self.model
        self._arm_qadr = [
            m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j)]
            for j in sim_scene.ARM_JOINTS
        ]
        self._door_qadr = {
            name: m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, d.joint)]
            for name, d in DOORS.items()
        }
        self._bodies: dict[int, Any] = {}
        self._last: dict[int, np.ndarray] = {}
        mujoco.mj_kinematics(m, self.data)
        scene.add_grid(f"{_ROOT}/floor", width=2.0, height=2.0, cell_size=0.1, position=(0, 0, 0))
        self._build(scene)
        self.tool = scene.add_frame("/tool", axes_length=0.08, axes_radius=0.004)
        self.desired = scene.add_frame("/desired", axes_length=0.05, axes_radius=0.002)

    def _build(self, scene: Any) -> None:
        m, d = self.model, self.data
        by_body: dict[int, list[int]] = {}
        for g in range(m.ngeom):
            if m.geom_group[g] != _VISUAL_GROUP or m.geom_type[g] == _PLANE:
                continue
            by_body.setdefault(int(m.geom_bodyid[g]), []).append(g)
        # bodies without a visual geom: show their collision geoms instead
        for g in range(m.ngeom):
            b = int(m.geom_bodyid[g])
            if b not in by_body and m.geom_type[g] != _PLANE and m.geom_rgba[g][3] > 0:
                by_body.setdefault(-b - 1, []).append(g)
        for key, geoms in by_body.items():
            b = key if key >= 0 else -key - 1
            name = f"{_ROOT}/b{b}"
            if b not in self._bodies:
                self._bodies[b] = scene.add_frame(
                    name, show_axes=False, position=d.xpos[b].copy(), wxyz=d.xquat[b].copy()
                )
                self._last[b] = np.concatenate([d.xpos[b], d.xquat[b]])
            for g in geoms:
                self._add_geom(scene, f"{name}/g{g}", g)

    def _add_geom(self, scene: Any, name: str, g: int) -> None:
        m = self.model
        kind, size = int(m.geom_type[g]), m.geom_size[g]
        pos, quat, color = m.geom_pos[g], m.geom_quat[g], _rgb(m.geom_rgba[g])
        opacity = float(m.geom_rgba[g][3]) if m.geom_rgba[g][3] < 1 else None
        common = {"position": pos, "wxyz": quat, "opacity": opacity, "cast_shadow": False}
        if kind == _BOX:
            scene.add_box(name, color=color, dimensions=2 * size[:3], **common)
        elif kind in (_SPHERE, _ELLIPSOID):
            scene.add_icosphere(name, radius=float(size[0]), color=color, subdivisions=2, **common)
        elif kind in (_CAPSULE, _CYLINDER):
            # viser cylinders run along their local z, like MuJoCo's
            scene.add_cylinder(
                name,
                radius=float(size[0]),
                height=float(2 * size[1]),
                color=color,
                radial_segments=12,
                **common,
            )
            if kind == _CAPSULE:
                rot = np.zeros(9)
                self._mj.mju_quat2Mat(rot, quat)
                axis = rot.reshape(3, 3)[:, 2] * size[1]
                for i, end in enumerate((pos + axis, pos - axis)):
                    scene.add_icosphere(
                        f"{name}_{i}",
                        radius=float(size[0]),
                        color=color,
                        subdivisions=1,
                        position=end,
                        opacity=opacity,
                        cast_shadow=False,
                    )

    def update(self, q: np.ndarray, door: str | None, door_angle: float | None) -> int:
        """Pose the model (q (7,) rad; door angle rad) and move the bodies that moved;
        returns how many scene nodes were updated. Doors other than ``door`` are drawn
        closed (the twin's resets close every door that is not the task's; the truth
        carries the task door's angle only), so a reset to another task never leaves
        the previous task's door drawn open."""
        d = self.data
        d.qpos[self._arm_qadr] = q[:7]
        for name, adr in self._door_qadr.items():
            d.qpos[adr] = door_angle if name == door and door_angle is not None else 0.0
        self._mj.mj_kinematics(self.model, d)
        moved = 0
        for b, handle in self._bodies.items():
            pose = np.concatenate([d.xpos[b], d.xquat[b]])
            if np.max(np.abs(pose - self._last[b])) > 1e-5:
                handle.position = d.xpos[b].copy()
                handle.wxyz = d.xquat[b].copy()
                self._last[b] = pose
                moved += 1
        return moved

    def set_frames(self, tool: tuple[np.ndarray, np.ndarray], desired: tuple) -> None:
        self.tool.position, self.tool.wxyz = tool
        self.desired.position, self.desired.wxyz = desired
