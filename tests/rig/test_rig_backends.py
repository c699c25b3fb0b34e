"""Backends by name; the Polymetis adapter imports without polymetis and says how to get it."""

from __future__ import annotations

import pytest

from backend.rig.backends import ROBOTS, make_robot
from backend.rig.polymetis import PolymetisRobot
from backend.rig.rig import Rig
from backend.rig.robot import RobotError


def test_unknown_backend_lists_the_valid_names() -> None:
    with pytest.raises(ValueError, match="twin, polymetis"):
        make_robot("ur5")
    assert set(ROBOTS) == {"twin", "polymetis"}


def test_polymetis_missing_is_a_clear_error_on_connect() -> None:
    robot = make_robot("polymetis")
    assert isinstance(robot, PolymetisRobot) and not robot.connected
    with pytest.raises(RobotError, match=r"polymetis is not installed.*--robot twin"):
        Rig(lambda: robot).start()
