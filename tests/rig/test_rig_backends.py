"""Backends by name; the Polymetis adapter imports without polymetis and says how to get it."""

from __future__ import annotations

import pytest

from backend.rig.backends import ROBOTS, make_robot
from backend.rig.errors import RobotError
from backend.rig.polymetis import PolymetisRobot
from backend.rig.rig import Rig


def test_unknown_backend_lists_the_valid_names() -> None:
    with pytest.raises(ValueError, match="twin, polymetis, panda"):
        make_robot("ur5")
    assert set(ROBOTS) == {"twin", "polymetis", "panda"}


def test_polymetis_missing_is_a_clear_error_on_connect() -> None:
    robot = make_robot("polymetis")
    assert isinstance(robot, PolymetisRobot) and not robot.connected
    with pytest.raises(RobotError, match=r"polymetis is not installed.*--robot twin"):
        Rig(lambda: robot).start()


def test_polymetis_tool_offset_round_trips() -> None:
    import numpy as np

    from backend.rig.polymetis import PolymetisConfig
    from sim.transforms import rotvec_to_quat

    robot = PolymetisRobot(PolymetisConfig(tool_offset_quat=tuple(rotvec_to_quat([0, 0, 0.3]))))
    pos, quat = np.array([0.5, -0.1, 0.4]), rotvec_to_quat([0.2, -0.4, 0.1])
    tool = robot._tool_from_flange(pos, quat)
    back = robot._flange_from_tool(*tool)
    assert np.allclose(back[0], pos) and np.allclose(back[1], quat)
    assert np.isclose(np.linalg.norm(tool[0] - pos), 0.16)  # the default membrane offset


def test_call_from_the_rig_thread_is_refused(fake_rig: Rig) -> None:
    errors: list[BaseException] = []

    def hook(snap) -> None:
        try:
            fake_rig.call("robot_state")
        except RuntimeError as exc:
            errors.append(exc)

    remove = fake_rig.add_step_hook(hook)
    fake_rig.wait_ticks(2)
    remove()
    assert errors and "rig thread" in str(errors[0])


def test_polymetis_cameras_are_the_rigs_cameras() -> None:
    from pathlib import Path

    from backend.rig.polymetis import PolymetisConfig, camera_specs

    specs = camera_specs(PolymetisConfig(wrist_camera=2, sts_camera="/dev/video4"))
    assert {n: s.kind for n, s in specs.items()} == {"wrist": "device", "sts": "v4l2"}
    specs = camera_specs(PolymetisConfig(sts_camera="clip.mp4", image_size=(160, 120)))
    assert set(specs) == {"sts"} and specs["sts"].source == Path("clip.mp4")
    assert specs["sts"].size == (160, 120)
