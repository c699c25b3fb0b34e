"""Running workflow programs without a server: the same rig core, ticked in this thread.

Workflow programs are rig programs (:mod:`backend.rig.programs`): ``fn(robot, ctx,
...)`` generators that issue commands, ``yield`` once per control period and then read
``ctx.state``. The studio runs them in its rig thread; scripts, the CLI and tests run
them here, through :class:`backend.rig.core.RigCore` ticked as fast as it goes, so both
paths share STS processing, safety checks and recording.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from backend.rig.core import RigCore
from backend.rig.lease import Lease
from backend.rig.programs import ProgramHandle
from backend.rig.robot import RobotBackend
from backend.rig.safety import SafetyLimits
from backend.rig.snapshot import Snapshot, SnapshotHub
from backend.rig.tactile import TactileChannel


class HeadlessRig:
    """A connected backend (the twin by default) and a rig core to run programs on."""

    def __init__(
        self, backend: RobotBackend | None = None, store=None, images: bool = True
    ) -> None:
        if backend is None:
            from backend.rig.twin_robot import TwinRobot

            backend = TwinRobot(render=images)
        self.backend = backend
        if not backend.connected:
            backend.connect()
        self.core = RigCore(
            backend,
            limits=SafetyLimits(),
            lease=Lease(),
            hub=SnapshotHub(),
            store=store,
            tactile=TactileChannel(),
            images=images,
            realtime=False,
        )
        self.core.publish_initial()

    def run(
        self,
        fn: Callable[..., Any],
        *args: Any,
        name: str | None = None,
        progress=None,
        **kwargs: Any,
    ) -> Any:
        """Run ``fn(robot, ctx, *args, **kwargs)`` to the end; return its result or raise."""
        handle = ProgramHandle(str(name or getattr(fn, "__name__", "program")), "headless")
        self.core.start_program(handle=handle, fn=fn, args=args, kwargs=kwargs)
        last = -1.0
        while not handle.done():
            self.core.tick()
            if progress is not None and handle.progress != last:
                last = handle.progress
                progress(handle.progress, handle.message)
        return handle.wait(0)

    def close(self) -> None:
        self.core.shutdown("headless run finished")
        self.backend.disconnect()


def pose7(snap: Snapshot) -> np.ndarray:
    """(7,) measured tool pose of a snapshot: xyz m, quaternion wxyz."""
    return np.concatenate([snap.tool_pos, snap.tool_quat])


def wrench4(snap: Snapshot) -> np.ndarray:
    """F~ of a snapshot, zeros when there is none (visual mode)."""
    return np.zeros(4) if snap.wrench is None else np.asarray(snap.wrench, float)
