"""The rig: one thread that owns the robot backend, a command queue, a snapshot hub.

Thread-safe entry points (HTTP handlers, UI callbacks, scripts): :meth:`Rig.call` and
the typed wrappers below it, :meth:`Rig.run_program`, :meth:`Rig.add_step_hook`, the
:attr:`Rig.lease` and the :attr:`Rig.hub`. Everything else happens in the rig thread
(:class:`backend.rig.core.RigCore`). See :mod:`backend.rig` for the whole picture.
"""

from __future__ import annotations

import logging
import queue
import threading
import time
from collections.abc import Callable
from concurrent.futures import Future
from dataclasses import dataclass, field
from typing import Any

from backend import store as st
from backend.rig.commands import COMMANDS, CommandCore
from backend.rig.core import RigCore, StepHook
from backend.rig.errors import ProgramBusy, RigFaulted, RigNotRunning, RigTimeout
from backend.rig.lease import Lease
from backend.rig.programs import ProgramHandle
from backend.rig.robot import RobotBackend, RobotState
from backend.rig.safety import SafetyLimits
from backend.rig.snapshot import Snapshot, SnapshotHub
from backend.rig.tactile import TactileChannel
from backend.sts.config import StsConfig

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class RigConfig:
    """realtime: pace the loop at the backend's control rate (10 Hz); False steps as fast
    as possible (headless runs, tests). speed: with realtime, run this many times faster
    than real time (tests). lease_ttl_s: deadman timeout. images: put camera images in
    snapshots (and recordings). command_timeout_s: default for :meth:`Rig.call`."""

    realtime: bool = True
    speed: float = 1.0
    lease_ttl_s: float = 3.0
    limits: SafetyLimits = field(default_factory=SafetyLimits)
    sts: StsConfig | None = None
    images: bool = True
    command_timeout_s: float = 30.0

    def __post_init__(self) -> None:
        if not self.speed > 0:
            raise ValueError(f"speed must be > 0 (times real time), got {self.speed}")
        if not self.lease_ttl_s > 0:
            raise ValueError(f"lease_ttl_s must be > 0 s, got {self.lease_ttl_s}")


@dataclass
class _Command:
    name: str
    token: str | None  # the caller's lease token (motion commands)
    caller: str  # who the caller says it is (logs only)
    kwargs: dict[str, Any]
    future: Future


_STOP = object()


class Rig:
    """See the module docstring. ``robot_factory`` is called in the rig thread."""

    def __init__(
        self,
        robot_factory: Callable[[], RobotBackend],
        config: RigConfig | None = None,
        store: st.Store | None = None,
    ) -> None:
        self.config = config or RigConfig()
        self._runs: dict[int, ProgramHandle] = {}
        self.store = store
        self.lease = Lease(self.config.lease_ttl_s)
        self.hub = SnapshotHub()
        self._factory = robot_factory
        self._queue: queue.Queue[Any] = queue.Queue()
        self._thread: threading.Thread | None = None
        self._started = threading.Event()
        self._stopping = threading.Event()
        self._start_error: BaseException | None = None
        self._core: RigCore | None = None
        self._hooks_lock = threading.Lock()
        self.kind: str | None = None
        self.period_s: float = 0.1
        self.ticks = 0
        self.overruns = 0

    # ------------------------------------------------------------ lifecycle
    def start(self, timeout: float = 120.0) -> Rig:
        """Start the thread, connect the backend, publish the first snapshot; raises the
        backend's connect error (e.g. polymetis missing)."""
        if self._thread is not None:
            raise RuntimeError("the rig was already started")
        self._thread = threading.Thread(target=self._run, name="rig", daemon=True)
        self._thread.start()
        if not self._started.wait(timeout):
            raise RigTimeout(f"the robot backend did not connect within {timeout} s")
        if self._start_error is not None:
            self._thread.join(5.0)
            raise self._start_error
        return self

    def stop(self, timeout: float = 10.0) -> None:
        """Stop the loop: cancel the program, abort the open episode, hold, disconnect."""
        if self._thread is None:
            return
        self._stopping.set()
        self._queue.put(_STOP)
        self._thread.join(timeout)
        if self._thread.is_alive():
            log.error("the rig thread did not stop within %s s", timeout)

    @property
    def running(self) -> bool:
        return (
            self._thread is not None
            and self._thread.is_alive()
            and self._started.is_set()
            and not self._stopping.is_set()
        )

    def __enter__(self) -> Rig:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    # ------------------------------------------------------------ the thread
    def _run(self) -> None:
        try:
            backend = self._factory()
            backend.connect()
            core = RigCore(
                backend,
                limits=self.config.limits,
                lease=self.lease,
                hub=self.hub,
                store=self.store,
                tactile=TactileChannel(self.config.sts),
                images=self.config.images,
                realtime=self.config.realtime,
            )
            core.publish_initial()
        except BaseException as exc:
            self._start_error = exc
            self._started.set()
            return
        self._core, self.kind, self.period_s = core, backend.kind, core.period_s
        self._started.set()
        log.info(
            "rig running: %s backend at %.0f Hz (%s)",
            backend.kind,
            1.0 / core.period_s,
            "real time" if self.config.realtime else "as fast as possible",
        )
        try:
            deadline = time.monotonic()
            while not self._stopping.is_set():
                # config may be replaced live; a program may slow its own periods (pace)
                wall_period = core.period_s / (self.config.speed * core.pace)
                if self.config.realtime:
                    deadline += wall_period
                    self._drain(core, deadline)
                    now = time.monotonic()
                    if now > deadline + wall_period:  # fell behind: do not try to catch up
                        self.overruns += 1
                        deadline = now
                else:
                    self._drain(core, None)
                if self._stopping.is_set():
                    break
                core.tick()
                self.ticks += 1
        except BaseException:
            log.exception("the rig loop crashed")
        finally:
            self._stopping.set()
            try:
                core.shutdown()
            finally:
                self._fail_pending()
                try:
                    backend.disconnect()
                except Exception:
                    log.exception("disconnecting the robot backend failed")
            log.info("rig stopped after %d periods", self.ticks)

    def _drain(self, core: RigCore, deadline: float | None) -> None:
        """Run queued commands until ``deadline`` (monotonic s), or those already queued."""
        while True:
            if deadline is None:
                try:
                    item = self._queue.get_nowait()
                except queue.Empty:
                    return
            else:
                left = deadline - time.monotonic()
                try:
                    item = self._queue.get(timeout=left) if left > 0 else self._queue.get_nowait()
                except queue.Empty:
                    return
            if item is _STOP:
                return
            self._execute(core, item)

    def _execute(self, core: RigCore, cmd: _Command) -> None:
        if not cmd.future.set_running_or_notify_cancel():
            return  # the caller gave up waiting
        spec = COMMANDS[cmd.name]  # submit() checked the name
        try:
            client = None  # the holder's client id, once its token was checked
            if spec.motion:
                client = self.lease.require(cmd.token, spec.verb, cmd.caller)
                if core.fault is not None and cmd.name != "recover":
                    raise RigFaulted(
                        f"the rig is faulted ({core.fault['reason']}); recover first "
                        "(POST /rig/recover) after making the scene safe"
                    )
            if spec.exclusive and core.program is not None:
                raise ProgramBusy(
                    f"program {core.program.handle.name!r} is running and owns the arm; "
                    "cancel it first"
                )
            view: CommandCore = core  # the rows see the core through their protocol
            result = spec.fn(view, client, **cmd.kwargs)
        except BaseException as exc:
            cmd.future.set_exception(exc)
        else:
            cmd.future.set_result(result)
        finally:
            if spec.motion:
                self.lease.extend(cmd.token)

    def _fail_pending(self) -> None:
        while True:
            try:
                item = self._queue.get_nowait()
            except queue.Empty:
                return
            if item is not _STOP and item.future.set_running_or_notify_cancel():
                item.future.set_exception(RigNotRunning("the rig stopped"))

    # ------------------------------------------------------------ commands
    def submit(
        self, name: str, *, token: str | None = None, caller: str = "", **kwargs: Any
    ) -> Future:
        """Queue command ``name`` (a row of :data:`backend.rig.commands.COMMANDS`).
        ``token``: the lease token from :meth:`Lease.acquire` (motion commands need the
        holder's); ``caller``: who asks, as a label for the log of a refusal."""
        if name not in COMMANDS:
            raise KeyError(f"unknown rig command {name!r}; valid: {', '.join(COMMANDS)}")
        if not self.running:
            raise RigNotRunning("the rig is not running")
        fut: Future = Future()
        self._queue.put(_Command(name, token, caller, kwargs, fut))
        return fut

    def call(
        self,
        name: str,
        *,
        token: str | None = None,
        caller: str = "",
        timeout: float | None = None,
        **kwargs: Any,
    ) -> Any:
        """Run command ``name`` in the rig thread and return its result or raise its error."""
        if threading.current_thread() is self._thread:
            raise RuntimeError(
                f"Rig.call({name!r}) from the rig thread would wait for itself; in a program "
                "or step hook use the robot and ctx it was given"
            )
        fut = self.submit(name, token=token, caller=caller, **kwargs)
        wait = self.config.command_timeout_s if timeout is None else timeout
        try:
            return fut.result(wait)
        except TimeoutError:
            fut.cancel()
            raise RigTimeout(f"the rig did not run {name!r} within {wait} s") from None

    def reset(
        self, task: str, seed: int = 0, *, token: str | None, caller: str = ""
    ) -> dict[str, Any]:
        return self.call("reset", token=token, caller=caller, task=task, seed=seed)

    def move_to_joints(
        self, q: Any, task: str | None = None, *, token: str | None, caller: str = ""
    ) -> dict[str, Any]:
        return self.call("move_to_joints", token=token, caller=caller, q=q, task=task)

    def set_freedrive(self, on: bool, *, token: str | None, caller: str = "") -> dict[str, Any]:
        return self.call("freedrive", token=token, caller=caller, on=on)

    def apply_action(self, delta: Any, *, token: str | None, caller: str = "") -> dict[str, Any]:
        return self.call("action", token=token, caller=caller, delta=delta)

    def set_desired_pose(
        self, pos: Any, quat: Any, *, token: str | None, caller: str = ""
    ) -> dict[str, Any]:
        return self.call("pose", token=token, caller=caller, pos=pos, quat=quat)

    def set_hand_target(
        self, pos: Any, quat: Any = None, *, token: str | None, caller: str = ""
    ) -> dict[str, Any]:
        return self.call("hand_target", token=token, caller=caller, pos=pos, quat=quat)

    def set_sts_mode(self, mode: str, *, token: str | None, caller: str = "") -> dict[str, Any]:
        return self.call("sts_mode", token=token, caller=caller, mode=mode)

    def recover(self, *, token: str | None, caller: str = "") -> dict[str, Any]:
        return self.call("recover", token=token, caller=caller)

    def start_recording(
        self, *, token: str | None, caller: str = "", **begin_kwargs: Any
    ) -> st.Episode:
        return self.call("start_recording", token=token, caller=caller, **begin_kwargs)

    def stop_recording(
        self, *, token: str | None, caller: str = "", **finish_kwargs: Any
    ) -> st.Episode:
        return self.call("stop_recording", token=token, caller=caller, **finish_kwargs)

    def abort_recording(self, reason: str, *, token: str | None, caller: str = "") -> st.Episode:
        return self.call("abort_recording", token=token, caller=caller, reason=reason)

    # ------------------------------------------------------------ programs and hooks
    def run_program(
        self,
        fn: Callable[..., Any],
        *args: Any,
        token: str | None,
        name: str | None = None,
        caller: str = "",
        **kwargs: Any,
    ) -> ProgramHandle:
        """Start ``fn(robot, ctx, *args, **kwargs)`` in the rig thread under the lease whose
        ``token`` the caller presents (see :mod:`backend.rig.programs`); returns once it
        started. The handle's ``client_id`` is the holder's id."""
        handle = ProgramHandle(str(name or getattr(fn, "__name__", "program")), caller)
        self.call(
            "start_program",
            token=token,
            caller=caller,
            handle=handle,
            fn=fn,
            args=args,
            kwargs=kwargs,
        )
        self._runs[handle.id] = handle
        while len(self._runs) > 50:  # keep the latest runs for their results
            self._runs.pop(next(iter(self._runs)))
        return handle

    def program_run(self, run_id: int) -> ProgramHandle | None:
        """A program started on this rig by its id (the latest 50), finished or not."""
        return self._runs.get(run_id)

    @property
    def program(self) -> ProgramHandle | None:
        core = self._core
        p = core.program if core is not None else None
        return None if p is None else p.handle

    def add_step_hook(self, hook: StepHook) -> Callable[[], None]:
        """Call ``hook(snapshot)`` in the rig thread after every period; returns the remover."""
        if self._core is None:
            raise RigNotRunning("start the rig before adding step hooks")
        core = self._core
        with self._hooks_lock:
            core.step_hooks = [*core.step_hooks, hook]

        def remove() -> None:
            with self._hooks_lock:
                core.step_hooks = [h for h in core.step_hooks if h is not hook]

        return remove

    # ------------------------------------------------------------ state
    @property
    def latest(self) -> Snapshot:
        snap = self.hub.latest
        if snap is None:
            raise RigNotRunning("the rig has not published a snapshot yet; start it first")
        return snap

    def robot_state(self) -> RobotState:
        """The backend's state right now (no images), read in the rig thread."""
        return self.call("robot_state")

    def wait_ticks(self, n: int, timeout: float = 30.0) -> Snapshot:
        """Block until ``n`` more snapshots were published; return the last."""
        snap = self.latest
        target = snap.seq + n
        end = time.monotonic() + timeout
        while snap.seq < target:
            left = end - time.monotonic()
            nxt = self.hub.wait_newer(snap.seq, max(0.0, left))
            if nxt is None:
                raise RigTimeout(f"fewer than {n} snapshots within {timeout} s")
            snap = nxt
        return snap
