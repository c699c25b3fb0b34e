"""What the rig thread owns and does each control period (see :mod:`backend.rig`).

:class:`RigCore` lives entirely in the rig thread: the backend, the guarded robot, the
STS channel, the recorder, the running program and the fault state. One
:meth:`RigCore.tick` is one control period:

1. lease events: a holder that released or timed out stops motion (deadman);
2. the running program advances to its next ``yield``;
3. the backend steps (a raised error or ``state.extra["fault"]`` is a fault);
4. the measured state is checked against the workspace box and joint limits;
5. F~ and contact from the STS frame (tactile mode);
6. the snapshot is built, the open episode gets its step, the snapshot is published;
7. step hooks run.
"""

from __future__ import annotations

import dataclasses
import logging
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from backend import store as st
from backend.rig.errors import ProgramBusy, RecordingError
from backend.rig.guarded import GuardedRobot
from backend.rig.lease import Lease
from backend.rig.programs import ProgramContext, ProgramFn, ProgramHandle
from backend.rig.recorder import Recorder
from backend.rig.robot import RobotBackend, RobotState
from backend.rig.safety import SafetyLimits
from backend.rig.snapshot import Snapshot, SnapshotHub
from backend.rig.tactile import TactileChannel

log = logging.getLogger(__name__)

StepHook = Callable[[Snapshot], None]


@dataclasses.dataclass
class ActiveProgram:
    handle: ProgramHandle
    ctx: ProgramContext
    gen: Any
    epoch: int


class RigCore:
    """The rig thread's state; nothing here is thread-safe (see the module docstring)."""

    def __init__(
        self,
        backend: RobotBackend,
        *,
        limits: SafetyLimits,
        lease: Lease,
        hub: SnapshotHub,
        store: st.Store | None,
        tactile: TactileChannel,
        images: bool,
        realtime: bool,
    ) -> None:
        self.backend = backend
        self.period_s = 1.0 / float(backend.control_hz)
        self.tactile = tactile
        self.robot = GuardedRobot(backend, limits, tactile)
        self.limits = limits
        self.lease = lease
        self.hub = hub
        self.store = store
        self.recorder = Recorder(store, self.period_s, backend.sts_sensor)
        self.images = images
        self.realtime = realtime
        self.fault: dict[str, Any] | None = None
        self.program: ActiveProgram | None = None
        #: the running program's pace (times the rig's speed): < 1 slows the loop, on the
        #: twin only (a replay at 0.25x so that a person can press Mode switch in time)
        self.pace = 1.0
        self.step_hooks: list[StepHook] = []
        self._box_suspended = False
        self._seq = 0
        self._last_state: RobotState | None = None
        #: the exception of the backend step that faulted the rig (None: no such fault)
        self.step_error: Exception | None = None

    # the scene's task and seed live on the guarded robot, so that a program's reset
    # (replay, calibrate) shows in snapshots as much as an operator's
    @property
    def task(self) -> str | None:
        return self.robot.task

    @task.setter
    def task(self, value: str | None) -> None:
        self.robot.task = value

    @property
    def seed(self) -> int | None:
        return self.robot.seed

    @seed.setter
    def seed(self, value: int | None) -> None:
        self.robot.seed = value

    # ------------------------------------------------------------ start
    def publish_initial(self) -> None:
        state = self.backend.state(images=self.images)
        self._last_state = state
        self.hub.publish(self._snapshot(state, self.tactile.update(state.sts_mode, None), 0.0))

    # ------------------------------------------------------------ the period
    def tick(self) -> Snapshot:
        t0 = time.perf_counter()
        for ev in self.lease.take_events():
            if ev.kind in ("released", "expired", "revoked"):
                self.stop_motion(f"control lease of {ev.client_id!r} {ev.kind}")
        self._advance_program()
        self._gate_images()
        state = self._step_backend()
        faulted = self.fault is not None
        if state.extra.get("fault") and self.fault is None:
            self.set_fault(str(state.extra["fault"]), "robot")
        self._monitor(state)
        if self.fault is not None and not faulted:  # show the hold in this very snapshot
            state = self._refresh_commanded(state)
        reading = self.tactile.update(state.sts_mode, state.sts_rgb)
        snap = self._snapshot(state, reading, 0.0)
        fields = self.program.ctx.take_step_fields() if self.program else {}
        if self.recorder.open is not None:
            try:
                self.recorder.record(
                    snap,
                    action=fields.get("action", self.robot.last_action),
                    mode_label=fields.get("mode_label"),
                    extra_truth=fields.get("truth"),
                    sts_restart=self.tactile.frame_restart,
                )
            except st.StoreError as exc:
                self.recorder.abort(f"recording failed: {exc}")
            except Exception as exc:  # a disk's I/O error, a bug: the recording ends,
                # the rig (and the arm it holds) goes on
                log.exception("recording failed")
                self.recorder.abort(f"recording failed: {type(exc).__name__}: {exc}")
        self.robot.last_action = None
        snap = dataclasses.replace(
            snap,
            recording=self.recording_info(),
            program=self.program_info(),
            tick_ms=(time.perf_counter() - t0) * 1e3,
        )
        self.hub.publish(snap)
        for hook in list(self.step_hooks):
            try:
                hook(snap)
            except Exception:
                log.exception("rig step hook %r failed", hook)
        return snap

    def _gate_images(self) -> None:
        """Render (or read) the cameras only while they are watched, recorded or used by a
        program: an idle studio costs a few per cent of a core instead of two renders and
        an STS frame processed every period. Back on, the STS tracker restarts from its
        reference (the dots moved while nobody looked)."""
        wanted = self.images and (
            self.recorder.open is not None or self.program is not None or self.hub.images_wanted()
        )
        if wanted and not self.backend.images_wanted:
            self.tactile.resume()
        self.backend.images_wanted = wanted
        # only in real time: a rig running as fast as it can would spin resting periods
        # back to back and starve the HTTP threads of the GIL (measured: requests timed out)
        self.backend.idle = self.realtime and self.recorder.open is None and self.program is None

    def _step_backend(self) -> RobotState:
        try:
            state = self.backend.step()
            self._last_state = state
            return state
        except Exception as exc:
            log.exception("robot step failed")
            if self.fault is None:
                self.step_error = exc
            self.set_fault(f"robot step failed: {type(exc).__name__}: {exc}", "robot")
        try:
            state = self.backend.state(images=self.images)
            self._last_state = state
            return state
        except Exception:
            assert self._last_state is not None
            return self._last_state

    def _refresh_commanded(self, state: RobotState) -> RobotState:
        try:
            now = self.backend.state()
        except Exception:
            return state
        return dataclasses.replace(
            state,
            freedrive=now.freedrive,
            desired_pos=now.desired_pos,
            desired_quat=now.desired_quat,
        )

    def _monitor(self, state: RobotState) -> None:
        if self._box_suspended and self.limits.inside_box(state.tool_pos):
            self._box_suspended = False
        if self.fault is not None:
            return
        reason = self.limits.state_fault(
            np.asarray(state.tool_pos), np.asarray(state.q), check_box=not self._box_suspended
        )
        if reason is not None:
            self.set_fault(reason, "safety")

    def _snapshot(self, state: RobotState, reading: Any, tick_ms: float) -> Snapshot:
        self._seq += 1
        images = {}
        if state.wrist_rgb is not None:
            images["wrist"] = state.wrist_rgb
        if state.sts_rgb is not None:
            images["sts"] = state.sts_rgb
        return Snapshot(
            seq=self._seq,
            wall_time=time.time(),
            t=float(state.t),
            kind=self.backend.kind,
            q=np.asarray(state.q, float),
            tool_pos=np.asarray(state.tool_pos, float),
            tool_quat=np.asarray(state.tool_quat, float),
            desired_pos=np.asarray(state.desired_pos, float),
            desired_quat=np.asarray(state.desired_quat, float),
            freedrive=bool(state.freedrive),
            sts_mode=str(state.sts_mode),
            wrench=reading.wrench,
            contact=reading.contact,
            sts_reference=reading.has_reference,
            images=images,
            truth=state.truth,
            task=self.task,
            seed=self.seed,
            resets=self.robot.resets,
            external_wrench=(
                None if state.external_wrench is None else np.asarray(state.external_wrench, float)
            ),
            fault=self.fault,
            lease=self.lease.info().to_dict(),
            recording=self.recording_info(),
            program=self.program_info(),
            realtime=self.realtime,
            tick_ms=tick_ms,
        )

    def recording_info(self) -> dict[str, Any] | None:
        ep = self.recorder.open
        return None if ep is None else ep.to_dict()

    @property
    def running(self) -> ProgramHandle | None:
        return None if self.program is None else self.program.handle

    def program_info(self) -> dict[str, Any] | None:
        return None if self.program is None else self.program.handle.to_dict()

    # ------------------------------------------------------------ stopping motion
    def _hold(self) -> None:
        try:
            self.robot.hold()
        except Exception:
            log.exception("could not hold the arm")

    def stop_motion(self, reason: str) -> None:
        """Deadman: hold the arm, cancel the program, abort the open episode."""
        log.warning("stopping motion: %s", reason)
        self._hold()
        if self.program is not None:
            self.program.handle.cancel(reason)
            self._end_program("cancelled")
        self.recorder.abort(f"deadman: {reason}")

    def set_fault(self, reason: str, source: str) -> None:
        """Fault: hold, cancel the program, abort the open episode; motion needs recover()."""
        if self.fault is not None:
            return
        log.error("rig fault (%s): %s", source, reason)
        self.fault = {"reason": reason, "source": source, "at": time.time()}
        self._hold()
        if self.program is not None:
            self.program.handle.cancel(f"fault: {reason}")
            self._end_program("cancelled")
        self.recorder.abort(f"fault: {reason}")

    def recover(self) -> bool:
        """Clear the fault (and the backend's, if it has ``clear_fault``). Outside the box,
        box monitoring waits until the tool is back inside it. False when not faulted."""
        if self.fault is None:
            return False
        clear = getattr(self.backend, "clear_fault", None)
        if callable(clear):
            clear()
        state = self.backend.state()
        self._box_suspended = not self.limits.inside_box(np.asarray(state.tool_pos))
        log.info("rig fault cleared (was: %s)", self.fault["reason"])
        self.fault = None
        self.step_error = None
        return True

    def refuse_while_recording(self, what: str) -> None:
        if self.recorder.open is not None:
            raise RecordingError(
                f"cannot {what} while episode {self.recorder.open.id} is recording; "
                "stop or abort the recording first"
            )

    # ------------------------------------------------------------ programs
    def start_program(
        self,
        *,
        handle: ProgramHandle,
        fn: ProgramFn,
        args: tuple[Any, ...],
        kwargs: dict[str, Any],
    ) -> ProgramHandle:
        if self.program is not None:
            raise ProgramBusy(f"program {self.program.handle.name!r} is running; cancel it first")
        ctx = ProgramContext(self, handle)
        handle.status = "running"
        try:
            out = fn(self.robot, ctx, *args, **kwargs)
        except Exception as exc:
            self.program = ActiveProgram(handle, ctx, None, self.lease.epoch)
            self._end_program("failed", error=exc)
            return handle
        if hasattr(out, "__next__") and hasattr(out, "close"):
            self.program = ActiveProgram(handle, ctx, out, self.lease.epoch)
        else:
            handle._end("succeeded", result=out)
        return handle

    def _advance_program(self) -> None:
        p = self.program
        if p is None:
            return
        if self.lease.epoch != p.epoch:
            p.handle.cancel("the control lease changed hands")
        if p.handle.cancel_requested:
            self._end_program("cancelled")
            return
        try:
            next(p.gen)
            p.ctx.ticks += 1
        except StopIteration as stop:
            self._end_program("succeeded", result=stop.value)
        except Exception as exc:
            log.exception("program %r failed", p.handle.name)
            self._end_program("failed", error=exc)

    def set_pace(self, pace: float) -> None:
        """Run the loop at ``pace`` times its speed until the program ends: 0.1 to 1, and
        below 1 on the twin only (a real robot runs in real time)."""
        if isinstance(pace, bool) or not isinstance(pace, int | float) or not 0.1 <= pace <= 1.0:
            raise ValueError(f"pace {pace!r} is not valid; give 0.1 to 1 (times real time)")
        if pace < 1.0 and self.backend.kind != "twin":
            raise ValueError(
                f"pace {pace} is for the twin only: the {self.backend.kind} robot runs in real time"
            )
        self.pace = float(pace)

    def _end_program(
        self, status: str, *, result: Any = None, error: BaseException | None = None
    ) -> None:
        p = self.program
        if p is None:
            return
        self.program = None
        self.pace = 1.0
        if status == "cancelled" and p.gen is not None:
            try:
                p.gen.close()
            except Exception:
                log.exception("program %r failed while being cancelled", p.handle.name)
        if status != "succeeded":
            self._hold()
        ep = self.recorder.open
        if ep is not None and ep.owner == f"program:{p.handle.name}":
            why = {
                "succeeded": "the program ended without finishing its episode",
                "failed": f"the program failed: {error}",
                "cancelled": f"the program was cancelled: {p.handle.cancel_reason}",
            }[status]
            self.recorder.abort(why)
        p.handle._end(status, result=result, error=error)

    # ------------------------------------------------------------ shutdown
    def shutdown(self, reason: str = "the rig stopped") -> None:
        if self.program is not None:
            self.program.handle.cancel(reason)
            self._end_program("cancelled")
        self.recorder.abort(reason)
        self._hold()
