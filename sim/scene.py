"""Where the twin's MJCF lives and the names the rest of the code relies on.

Image sizes, frames and the other conventions of the data are in :mod:`sim.contract`.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # the names below are read without loading MuJoCo (STS config, CLI)
    import mujoco

ASSETS = Path(__file__).parent / "assets"
SCENE_XML = ASSETS / "scene.xml"
ROBOT_XML = ASSETS / "panda_sts.xml"
CABINET_XML = ASSETS / "cabinet.xml"

ARM_JOINTS = tuple(f"joint{i}" for i in range(1, 8))
PAD_JOINTS = ("sts_pad_x", "sts_pad_y", "sts_pad_z", "sts_pad_twist")
TOOL_SITE = "tool"
HAND_BODY = "hand"
MEMBRANE_GEOM = "sts_membrane"
WRIST_CAMERA = "wrist_camera"
STS_CAMERA = "sts_camera"


def load_model(path: Path | str = SCENE_XML) -> mujoco.MjModel:
    """Compile an MJCF file (default: the twin's scene with robot and cabinet)."""
    import mujoco

    return mujoco.MjModel.from_xml_path(str(path))


def robot_geom_ids(model: mujoco.MjModel) -> set[int]:
    """Ids of every geom on the robot (bodies from link0 down, the STS finger included)."""
    import mujoco

    root = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "link0")
    ids = set()
    for g in range(model.ngeom):
        b = int(model.geom_bodyid[g])
        while b > 0 and b != root:
            b = int(model.body_parentid[b])
        if b == root:
            ids.add(g)
    return ids
