"""The rig: one owner thread for the robot (or twin) and its sensors.

Pieces (one idea per module):

- :mod:`~backend.rig.robot`: the :class:`RobotBackend` interface and :class:`RobotState`;
  :mod:`~backend.rig.twin_robot` (default), :mod:`~backend.rig.panda` (the real Panda
  through panda-python, described by a rig file: :mod:`~backend.rig.rigfile`, checked
  by :mod:`~backend.rig.check`; its :mod:`~backend.rig.cameras` and STS
  :mod:`~backend.rig.led` switch), :mod:`~backend.rig.polymetis` (the real Panda through
  Polymetis), :mod:`~backend.rig.backends` (the registry by name); hardware fakes are in
  ``tests/fakes/`` (``fake_panda.py`` behind the interface, ``fake_panda_py/`` and
  ``fake_serial.py`` behind panda-python and pyserial).
- :mod:`~backend.rig.rig`: :class:`Rig`, the thread, its command queue and the public,
  thread-safe API; :mod:`~backend.rig.core`: what the thread does each period.
- :mod:`~backend.rig.lease`: the control lease (deadman); :mod:`~backend.rig.safety`
  and :mod:`~backend.rig.guarded`: workspace box, joint limits, per-step caps.
- :mod:`~backend.rig.snapshot`: 10 Hz state snapshots and their hub;
  :mod:`~backend.rig.tactile`: F~ and contact from the STS image.
- :mod:`~backend.rig.programs`: workflows run inside the rig thread;
  :mod:`~backend.rig.recorder`: one store step per control period.
- :mod:`~backend.rig.errors`: every error the rig raises on purpose, under one base
  (:class:`~backend.rig.errors.RigError`).

Imports point one way: :mod:`~backend.rig.rig` imports the core and the command table;
the command table and the programs see the core through narrow protocols
(:class:`~backend.rig.commands.CommandCore`, :class:`~backend.rig.programs.ProgramCore`)
and never import it. The package imports :mod:`backend.store`, :mod:`backend.sts` and
:mod:`sim`; nothing above it (the API, the server, the workflows) is imported here.

Using it::

    rig = Rig(lambda: TwinRobot(render=True), RigConfig(realtime=True), store=store).start()
    token = rig.lease.acquire("ui-1").token         # motion needs the lease's token ...
    rig.reset("FlatHandleOpen", seed=3, token=token)
    rig.apply_action([0.01, 0, 0, 0, 0, 0], token=token)
    rig.lease.renew(token)                          # ... and a heartbeat within ttl (3 s)
    snap = rig.latest                               # or rig.hub.subscribe(callback)
    rig.stop()

Commands (:meth:`Rig.call` ``(name, *, token, caller, timeout, **kwargs)`` and the typed
wrappers ``reset``, ``move_to_joints``, ``set_freedrive``, ``apply_action``,
``set_desired_pose``, ``set_hand_target``, ``set_sts_mode``, ``recover``,
``start_recording``, ``stop_recording``, ``abort_recording``) are queued and run in the
rig thread between control periods; the caller gets the result or the raised error
(the rig's SafetyError, LeaseHeld/LeaseRequired, RigFaulted, ProgramBusy, RecordingError,
RigTimeout; the twin's ActionError/UnknownTaskError).

Program hook (for teach / replay / calibrate / evaluate)::

    def teach(robot: GuardedRobot, ctx: ProgramContext, task: str):
        robot.reset_task(task, seed=0)
        robot.set_freedrive(True)
        ctx.begin_episode(kind="raw", task=task)  # steps recorded from this period on
        while not done(ctx.state):                # ctx.state: the latest Snapshot
            ctx.report(progress, "recording")     # shown in snapshots / GET /rig/program
            ctx.set_step(mode_label="tactile")    # optional fields of this period's step
            yield                                 # one control period (0.1 s) passes
        ctx.finish_episode(outcome="success")
        return ctx.episode_id

    handle = rig.run_program(teach, "FlatHandleOpen", token=token, name="teach")
    handle.progress, handle.message, handle.status; handle.cancel(); handle.wait(timeout)

``rig.run_program(fn, *args, token, name=None, **kwargs) -> ProgramHandle`` needs
``token`` to be the lease holder's (the client id is only a label); one program at a time (ProgramBusy otherwise). ``fn(robot,
ctx, *args, **kwargs)`` runs in the rig thread; a generator is advanced once per period
*before* the backend steps; a plain function runs once. ``robot`` is the safety-checked
:class:`~backend.rig.guarded.GuardedRobot` (no ``step``: the rig steps). The program is
cancelled (GeneratorExit at its ``yield``) by ``handle.cancel()``, by a fault, by the
lease changing hands (release or deadman expiry) and by the rig stopping; the arm then
holds, and an episode the program began and did not finish is aborted with the reason.
While a program runs, operator ``reset``/``move_to_joints``/``action``/``pose`` are
refused; ``freedrive``, ``hand_target`` and ``sts_mode`` from the lease holder go through
(teach drags the hand, the operator presses Mode switch during a replay).

Over HTTP a program is offered by registering it with the studio:
``Studio(programs={"teach": ProgramSpec(teach_program, TeachParams, "teach a raw demo")})``
(:class:`backend.assembly.ProgramSpec`; ``sts-studio serve`` loads the dict
``backend.workflows.programs:PROGRAMS`` if that module exists); ``POST
/rig/programs/{name}`` validates the JSON body with the pydantic ``TeachParams`` and
calls ``rig.run_program(fn, token=<X-Lease-Token>, name=name, **params)``.

Recorder hook: ``ctx.begin_episode(**backend.store.begin_episode keywords)`` (task
defaults to the last reset's; start_joints/start_tool_pose to the arm's now),
``ctx.finish_episode(outcome=..., failure_reason=..., labels=..., notes=...)``,
``ctx.abort_episode(reason)``, ``ctx.episode_id``; the same from outside a program via
``rig.start_recording(token=..., kind=..., task=...)`` / ``rig.stop_recording(...)``.
While an episode is open, after every period the rig appends one step: t (s since the
first step, robot clock), measured/desired pose (7,), joints, the action applied by
``robot.apply_action`` that period (or ``ctx.set_step(action=...)``), STS mode,
``ctx.set_step(mode_label=...)``, F~ (4,) and contact (tactile mode), the twin's ground
truth (plus ``ctx.set_step(truth={...})``), and the wrist and STS images. One episode
at a time. A fault, the deadman or the rig stopping aborts it (kept for review).

Step hook: ``rig.add_step_hook(fn) -> remove``: ``fn(snapshot)`` in the rig thread after
every period (keep it fast; it must not block).

Faults: a backend error in ``step()``, ``state.extra["fault"]`` set by a backend (a
reflex), or the measured tool leaving the workspace box / a joint at its limit. The arm
holds, the program is cancelled, the open episode aborted; motion commands are refused
until ``rig.recover(token=...)`` (which calls the backend's ``clear_fault()`` if it has
one; outside the box, monitoring resumes once the tool is back inside).
"""
