"""Running workflow programs without a server: the same rig core, ticked in this thread.

Workflow programs are rig programs (:mod:`backend.rig.programs`): ``fn(robot, ctx,
...)`` generators that issue commands, ``yield`` once per control period and then read
``ctx.state``. The studio runs them in its rig thread; scripts, the CLI and tests run
them here, through :class:`backend.rig.core.RigCore` ticked as fast as it goes, so both
paths share STS processing, safety checks and recording.

One failing episode is one failed episode: when the twin itself fails during a program
(its step, sensor or reset raises), the program ends, its episode is aborted with the
error's text and kept, the rig is made ready again and :meth:`HeadlessRig.run` raises
:class:`EpisodeFailed`, so that a job of many episodes goes on with the next one.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from backend.rig.core import RigCore
from backend.rig.errors import RecordingError
from backend.rig.lease import Lease
from backend.rig.programs import ProgramCancelled, ProgramHandle
from backend.rig.robot import RobotBackend
from backend.rig.safety import SafetyLimits
from backend.rig.snapshot import Snapshot, SnapshotHub
from backend.rig.tactile import TactileChannel
from sim.errors import SimError


class EpisodeFailed(RuntimeError):
    """A program ended because the twin failed: ``reason`` names the error (its episode,
    ``episode_id`` or None if none was open, was aborted with the same text and keeps
    its ``steps`` recorded steps)."""

    def __init__(self, reason: str, episode_id: int | None, steps: int) -> None:
        super().__init__(reason)
        self.reason = reason
        self.episode_id = episode_id
        self.steps = steps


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
        """Run ``fn(robot, ctx, *args, **kwargs)`` to the end; return its result or raise
        (EpisodeFailed when the twin failed; see the module docstring)."""
        handle = ProgramHandle(str(name or getattr(fn, "__name__", "program")), "headless")
        recorder = self.core.recorder
        recorder.last_aborted = None
        self.core.start_program(handle=handle, fn=fn, args=args, kwargs=kwargs)
        last = -1.0
        while not handle.done():
            self.core.tick()
            if progress is not None and handle.progress != last:
                last = handle.progress
                progress(handle.progress, handle.message)
        try:
            return handle.wait(0)
        except SimError as exc:  # the program's own call into the twin failed
            raise self._episode_failed(f"the twin failed: {exc}") from exc
        except RecordingError as exc:
            if recorder.last_aborted is None:
                raise
            # the rig aborted the recording under the program (e.g. the disk filled)
            raise self._episode_failed(str(exc)) from exc
        except ProgramCancelled:
            error = self.core.step_error
            if error is None or self.backend.kind != "twin":
                raise
            # the twin's step failed: nothing physical to inspect, so no operator recovery
            self.core.recover()
            raise self._episode_failed(
                f"the twin failed: {type(error).__name__}: {error}"
            ) from error

    def _episode_failed(self, reason: str) -> EpisodeFailed:
        ep = self.core.recorder.last_aborted
        return EpisodeFailed(reason, None if ep is None else ep.id, 0 if ep is None else ep.steps)

    def close(self) -> None:
        self.core.shutdown("headless run finished")
        self.backend.disconnect()


def pose7(snap: Snapshot) -> np.ndarray:
    """(7,) measured tool pose of a snapshot: xyz m, quaternion wxyz."""
    return np.concatenate([snap.tool_pos, snap.tool_quat])


def wrench4(snap: Snapshot) -> np.ndarray:
    """F~ of a snapshot, zeros when there is none (visual mode)."""
    return np.zeros(4) if snap.wrench is None else np.asarray(snap.wrench, float)
