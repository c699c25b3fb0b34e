"""Programs: workflow code (teach, replay, calibrate, evaluate) run inside the rig thread.

A program is a function ``fn(robot, ctx, *args, **kwargs)`` where ``robot`` is the
safety-checked :class:`~backend.rig.guarded.GuardedRobot` and ``ctx`` a
:class:`ProgramContext`. If it returns a generator, the rig advances it once per
control period, *before* stepping the backend: the code between two ``yield``\\ s
issues this period's commands, and after the ``yield`` ``ctx.state`` is the snapshot of
the period that just ran. A plain function runs once. The generator's return value
becomes :attr:`ProgramHandle.result`.

A program ends as ``succeeded`` (returned), ``failed`` (raised; the arm holds and its
open episode is aborted with the error), or ``cancelled`` (:meth:`ProgramHandle.cancel`,
the control lease changing hands, a fault, or the rig stopping: ``GeneratorExit`` is
raised at its ``yield``, so ``try/finally`` runs, then the arm holds and its open
episode is aborted).
"""

from __future__ import annotations

import itertools
import threading
from collections.abc import Callable
from typing import Any, Protocol

from backend import store as st
from backend.rig.errors import ProgramCancelled
from backend.rig.guarded import GuardedRobot
from backend.rig.operator import OperatorInputs
from backend.rig.recorder import Recorder
from backend.rig.snapshot import Snapshot, SnapshotHub, to_jsonable
from backend.rig.tactile import TactileChannel

ProgramFn = Callable[..., Any]
FINAL = ("succeeded", "failed", "cancelled")
_ids = itertools.count(1)


class ProgramHandle:
    """What the caller of :meth:`Rig.run_program` gets back. Thread-safe."""

    def __init__(self, name: str, client_id: str) -> None:
        self.id = next(_ids)
        self.name = name
        self.client_id = client_id
        self.status = "pending"  # pending, running, succeeded, failed, cancelled
        self.progress = 0.0
        self.message = ""
        self.result: Any = None
        self.error: BaseException | None = None
        self.cancel_reason: str | None = None
        #: the operator inputs this run takes (Mode switch, Finish, verdict)
        self.operator = OperatorInputs(name)
        self._done = threading.Event()
        self._cancel = threading.Event()

    def cancel(self, reason: str = "cancelled by the caller") -> None:
        """Ask the rig to stop the program at its next ``yield``."""
        if self.cancel_reason is None:
            self.cancel_reason = reason
        self._cancel.set()

    @property
    def cancel_requested(self) -> bool:
        return self._cancel.is_set()

    def done(self) -> bool:
        return self._done.is_set()

    def wait(self, timeout: float | None = None) -> Any:
        """Block until the program ends; return its result or raise its error.

        TimeoutError if it is still running after ``timeout`` s; ProgramCancelled if
        it was cancelled."""
        if not self._done.wait(timeout):
            raise TimeoutError(f"program {self.name!r} still {self.status} after {timeout} s")
        if self.status == "cancelled":
            raise ProgramCancelled(f"program {self.name!r} cancelled: {self.cancel_reason}")
        if self.error is not None:
            raise self.error
        return self.result

    def _end(self, status: str, *, result: Any = None, error: BaseException | None = None) -> None:
        self.status, self.result, self.error = status, result, error
        if status == "succeeded":
            self.progress = 1.0
        self._done.set()

    def to_dict(self) -> dict[str, Any]:
        return {
            "id": self.id,
            "name": self.name,
            "client_id": self.client_id,
            "status": self.status,
            "progress": self.progress,
            "message": self.message,
            "error": None if self.error is None else str(self.error),
            "cancel_reason": self.cancel_reason,
            "result": _json_result(self.result) if self.status == "succeeded" else None,
            "operator": {
                "accepts": sorted(self.operator.accepts),
                "switch": None if self.operator.switch is None else self.operator.switch.to_dict(),
                "verdict": None
                if self.operator.verdict is None
                else self.operator.verdict.to_dict(),
            },
        }


def _json_result(value: Any) -> Any:
    """A program's result if it is plain JSON data (dicts, lists, numbers, text), else None."""
    out = to_jsonable(value)
    ok = (dict, list, str, int, float, bool, type(None))
    return (
        out
        if isinstance(out, ok)
        and not (isinstance(out, dict) and not all(isinstance(k, str) for k in out))
        else None
    )


class ProgramCore(Protocol):
    """What a :class:`ProgramContext` reads and drives of the rig thread's state
    (:class:`backend.rig.core.RigCore` is one; this module does not import it, so that
    the core can build contexts without a loop). Rig thread only."""

    @property
    def robot(self) -> GuardedRobot: ...

    @property
    def hub(self) -> SnapshotHub: ...

    @property
    def recorder(self) -> Recorder: ...

    @property
    def tactile(self) -> TactileChannel: ...

    @property
    def store(self) -> st.Store | None: ...

    @property
    def period_s(self) -> float:
        """The control period, s."""
        ...

    @property
    def task(self) -> str | None:
        """The scene's task (the last reset's; None before one)."""
        ...

    def set_pace(self, pace: float) -> None:
        """Run the loop at ``pace`` times its speed until the program ends."""
        ...


class ProgramContext:
    """The rig as a running program sees it (rig thread only; see the module docstring)."""

    def __init__(self, core: ProgramCore, handle: ProgramHandle) -> None:
        self._core = core
        self.handle = handle
        self.ticks = 0  # control periods since the program started
        self._step_fields: dict[str, Any] = {}

    # ------------------------------------------------------------ reading
    @property
    def state(self) -> Snapshot:
        """The latest snapshot (the period that just ran)."""
        snap = self._core.hub.latest
        assert snap is not None  # the rig publishes one before running anything
        return snap

    @property
    def period_s(self) -> float:
        return self._core.period_s

    @property
    def robot_kind(self) -> str:
        return self._core.robot.kind

    def set_pace(self, pace: float) -> None:
        """Slow this program's periods to ``pace`` x the rig's speed (twin only; reset
        when the program ends). See :meth:`backend.rig.core.RigCore.set_pace`."""
        self._core.set_pace(pace)

    @property
    def store(self) -> st.Store | None:
        return self._core.store

    @property
    def client_id(self) -> str:
        return self.handle.client_id

    @property
    def cancelled(self) -> bool:
        return self.handle.cancel_requested

    @property
    def operator(self) -> OperatorInputs:
        """The operator inputs of this run (:mod:`backend.rig.operator`)."""
        return self.handle.operator

    # ------------------------------------------------------------ reporting
    def report(self, progress: float | None = None, message: str | None = None) -> None:
        """Progress (0..1) and a one-line message, shown in snapshots and program status."""
        if progress is not None:
            self.handle.progress = min(1.0, max(0.0, float(progress)))
        if message is not None:
            self.handle.message = str(message)

    # ------------------------------------------------------------ recording
    def begin_episode(self, **begin_kwargs: Any) -> st.Episode:
        """Start recording (``backend.store.begin_episode`` keywords: kind, task, seed,
        start_joints, start_tool_pose, settings, parent_id, calibration_id, policy_id,
        labels, notes; start_joints/start_tool_pose default to the arm's now). The first
        step recorded is this period's."""
        begin_kwargs.setdefault("task", self._core.task)
        return self._core.recorder.begin(
            owner=f"program:{self.handle.name}", state=self._core.robot.state(), **begin_kwargs
        )

    def finish_episode(self, **finish_kwargs: Any) -> st.Episode:
        """Commit the episode (outcome, failure_reason, labels, notes). The step of the
        current period is not recorded; call it right after a ``yield``."""
        return self._core.recorder.finish(**finish_kwargs)

    def abort_episode(self, reason: str) -> st.Episode | None:
        return self._core.recorder.abort(reason)

    @property
    def episode_id(self) -> int | None:
        ep = self._core.recorder.open
        return None if ep is None else ep.id

    def set_step(
        self,
        *,
        action: Any = None,
        mode_label: str | None = None,
        truth: dict[str, Any] | None = None,
    ) -> None:
        """Fields of the step recorded for this period: action (6,) or (7,) (default: the
        delta applied by ``robot.apply_action``), mode label ("visual"/"tactile"), and
        extra ground-truth keys merged into the step's ground truth."""
        if action is not None:
            self._step_fields["action"] = action
        if mode_label is not None:
            self._step_fields["mode_label"] = mode_label
        if truth:
            self._step_fields.setdefault("truth", {}).update(truth)

    def take_step_fields(self) -> dict[str, Any]:
        fields, self._step_fields = self._step_fields, {}
        return fields

    def reset_sts_reference(self) -> None:
        """Take the next untouched tactile frame as the new STS reference."""
        self._core.tactile.release_reference()
        self._core.tactile.reset()

    def hold_sts_reference(self) -> bool:
        """Keep the current STS reference across later switches to tactile (see
        :meth:`backend.rig.tactile.TactileChannel.hold_reference`)."""
        return self._core.tactile.hold_reference()

    def release_sts_reference(self) -> None:
        self._core.tactile.release_reference()
