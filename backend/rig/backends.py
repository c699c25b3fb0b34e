"""Robot backends by name: what ``sts-studio serve --robot NAME`` can drive.

Each row maps a name to ``factory(**options) -> RobotBackend``; factories import their
module only when called (polymetis is optional and not on PyPI; panda-python is optional
and imported only on connect). ``panda`` takes ``rig=``: a
:class:`~backend.rig.rigfile.RigFile` or the path of one.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from backend.rig.robot import RobotBackend


def _twin(**options: Any) -> RobotBackend:
    from backend.rig.twin_robot import TwinRobot

    return TwinRobot(**options)


def _polymetis(**options: Any) -> RobotBackend:
    from backend.rig.polymetis import PolymetisConfig, PolymetisRobot

    return PolymetisRobot(PolymetisConfig(**options))


def _panda(*, rig: Any = None) -> RobotBackend:
    from backend.rig.panda import PandaRobot
    from backend.rig.rigfile import RigFile, load_rigfile

    if rig is None:
        raise ValueError("the panda backend needs a rig file (sts-studio serve --rig rig.toml)")
    return PandaRobot(rig if isinstance(rig, RigFile) else load_rigfile(Path(rig)))


ROBOTS: dict[str, Callable[..., RobotBackend]] = {
    "twin": _twin,
    "polymetis": _polymetis,
    "panda": _panda,
}


def make_robot(name: str, **options: Any) -> RobotBackend:
    """The backend called ``name``; ValueError lists the valid names."""
    try:
        factory = ROBOTS[name]
    except KeyError:
        raise ValueError(f"unknown robot backend {name!r}; valid: {', '.join(ROBOTS)}") from None
    return factory(**options)
