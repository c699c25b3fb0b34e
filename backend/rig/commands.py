"""The rig's command table: what callers may ask the rig thread to do, keyed by name.

Each row runs in the rig thread as ``fn(core, client, **kwargs)``. ``motion`` rows need
the caller to present the control lease's token (and count as its heartbeat); ``client``
is then the holder's client id (the label recorded as the actor), else None and are refused
while the rig is faulted (``recover`` excepted); ``exclusive`` rows are refused while a
program runs (the program owns the arm; cancel it first).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from backend import store as st
from backend.rig.errors import InputNotTaken, RecordingError
from backend.rig.programs import ProgramCore, ProgramFn, ProgramHandle


class CommandCore(ProgramCore, Protocol):
    """What the commands read and drive of the rig thread's state: a program's view
    (:class:`~backend.rig.programs.ProgramCore`) plus recovery, the recording guard and
    starting a program. :class:`backend.rig.core.RigCore` is one; this module does not
    import it, so that the rig can dispatch to these rows without a loop."""

    @property
    def seed(self) -> int | None:
        """The last reset's seed (None before one, or after a move to joints)."""
        ...

    def recover(self) -> bool:
        """Clear the fault; False when there was none."""
        ...

    def refuse_while_recording(self, what: str) -> None:
        """RecordingError naming ``what`` while an episode is recording."""
        ...

    @property
    def running(self) -> ProgramHandle | None:
        """The running program's handle (None when none runs)."""
        ...

    def start_program(
        self,
        *,
        handle: ProgramHandle,
        fn: ProgramFn,
        args: tuple[Any, ...],
        kwargs: dict[str, Any],
    ) -> ProgramHandle: ...


@dataclass(frozen=True)
class CommandSpec:
    fn: Callable[..., Any]
    motion: bool = True
    exclusive: bool = False
    verb: str = "command motion"


def _task(task: str | None) -> str | None:
    """``task`` checked against the task registry (UnknownTaskError lists the valid ones)."""
    from sim.tasks import get_task

    return None if task is None else get_task(task).name


def _pose(core: CommandCore) -> dict[str, list[float]]:
    s = core.robot.state()
    return {"desired_pos": s.desired_pos.tolist(), "desired_quat": s.desired_quat.tolist()}


def reset(core: CommandCore, client: str | None, *, task: str, seed: int = 0) -> dict[str, Any]:
    core.refuse_while_recording("reset the scene")
    _task(task)
    core.robot.reset_task(task, seed)
    return {"task": task, "seed": int(seed), **_pose(core)}


def move_to_joints(
    core: CommandCore, client: str | None, *, q: Any, task: str | None = None
) -> dict[str, Any]:
    core.refuse_while_recording("move to joints")
    core.robot.move_to_joints(q, task=_task(task))
    return _pose(core)


def freedrive(core: CommandCore, client: str | None, *, on: bool) -> dict[str, Any]:
    core.robot.set_freedrive(on)
    return {"freedrive": bool(on), **_pose(core)}


def action(core: CommandCore, client: str | None, *, delta: Any) -> dict[str, Any]:
    applied = core.robot.apply_action(delta, strict=True)
    return {"applied": np.asarray(applied).tolist(), **_pose(core)}


def pose(core: CommandCore, client: str | None, *, pos: Any, quat: Any) -> dict[str, Any]:
    core.robot.set_desired_pose(pos, quat)
    return _pose(core)


def hand_target(
    core: CommandCore, client: str | None, *, pos: Any, quat: Any = None
) -> dict[str, Any]:
    core.robot.set_hand_target(pos, quat)
    return {"hand_target": None if pos is None else list(pos)}


def sts_mode(core: CommandCore, client: str | None, *, mode: str) -> dict[str, Any]:
    core.robot.set_sts_mode(mode)
    return {"sts_mode": mode}


def _running(core: CommandCore, what: str) -> ProgramHandle:
    handle = core.running
    if handle is None:
        raise InputNotTaken(f"no program is running to take the {what}")
    return handle


def mode_switch(core: CommandCore, client: str | None) -> dict[str, Any]:
    """The operator's Mode switch during a replay with operator labels."""
    handle = _running(core, "Mode switch")
    handle.operator.press_switch(client)
    return {"program": handle.name, "pending": True}


def finish(
    core: CommandCore, client: str | None, *, outcome: str | None = None, reason: str | None = None
) -> dict[str, Any]:
    """End the running teach now and keep its demo; with ``outcome``, the operator's
    verdict on it too (what hardware has instead of the twin's automatic check)."""
    handle = _running(core, "Finish")
    handle.operator.require("finish", "Finish")  # both checked first: all or nothing
    if outcome is not None:
        handle.operator.require("verdict", "verdict")
        handle.operator.give_verdict(client, outcome, reason)
    handle.operator.request_finish(client)
    return {"program": handle.name, "finishing": True}


def verdict(
    core: CommandCore, client: str | None, *, outcome: str, reason: str | None = None
) -> dict[str, Any]:
    """The operator's success/failure verdict on the running program's episode."""
    handle = _running(core, "verdict")
    given = handle.operator.give_verdict(client, outcome, reason)
    return {"program": handle.name, "verdict": given.to_dict()}


def recover(core: CommandCore, client: str | None) -> dict[str, Any]:
    return {"recovered": core.recover()}


def start_recording(core: CommandCore, client: str | None, **begin_kwargs: Any) -> Any:
    if begin_kwargs.get("task") is None:
        if core.task is None:
            from sim.tasks import TASKS

            raise st.InvalidValue(
                "task",
                f"give the episode's task (valid: {', '.join(TASKS)}) or reset the scene first",
            )
        begin_kwargs["task"] = core.task
    _task(begin_kwargs["task"])
    if begin_kwargs.get("seed") is None and begin_kwargs.get("task") == core.task:
        begin_kwargs["seed"] = core.seed
    return core.recorder.begin(owner=client or "unknown", state=core.robot.state(), **begin_kwargs)


def stop_recording(core: CommandCore, client: str | None, **finish_kwargs: Any) -> Any:
    return core.recorder.finish(**finish_kwargs)


def abort_recording(core: CommandCore, client: str | None, *, reason: str) -> Any:
    if core.recorder.open is None:
        raise RecordingError("no episode is recording; nothing to abort")
    return core.recorder.abort(reason)


def robot_state(core: CommandCore, client: str | None) -> Any:
    return core.robot.state()


def start_program(core: CommandCore, client: str | None, **kwargs: Any) -> Any:
    kwargs["handle"].client_id = client  # the holder's id, not what the caller said
    return core.start_program(**kwargs)


COMMANDS: dict[str, CommandSpec] = {
    "reset": CommandSpec(reset, exclusive=True, verb="reset the scene"),
    "move_to_joints": CommandSpec(move_to_joints, exclusive=True, verb="move the arm"),
    "freedrive": CommandSpec(freedrive, verb="switch freedrive"),
    "action": CommandSpec(action, exclusive=True, verb="send an action"),
    "pose": CommandSpec(pose, exclusive=True, verb="set the desired pose"),
    "hand_target": CommandSpec(hand_target, verb="move the simulated hand"),
    "sts_mode": CommandSpec(sts_mode, verb="switch the STS mode"),
    "mode_switch": CommandSpec(mode_switch, verb="press Mode switch"),
    "finish": CommandSpec(finish, verb="finish the program"),
    "verdict": CommandSpec(verdict, verb="give a verdict"),
    "recover": CommandSpec(recover, verb="recover from a fault"),
    "start_recording": CommandSpec(start_recording, verb="start recording"),
    "stop_recording": CommandSpec(stop_recording, verb="stop recording"),
    "abort_recording": CommandSpec(abort_recording, verb="abort the recording"),
    "start_program": CommandSpec(start_program, exclusive=True, verb="start a program"),
    "robot_state": CommandSpec(robot_state, motion=False),
}
