"""Teach tab: task and seed, reset, freedrive, record/stop, discard; the hand handle.

On the twin the operator drags the transform handle in the 3-D view (the tool target,
base frame, m): outside a recording each drag queues ``hand_target`` (the twin's hand
pulls the tool there through a spring); while recording, the teach program reads the
handle every period. "Scripted demo" lets the twin's virtual human do the demo.
Recording is :func:`backend.workflows.teach.teach_program` run as a rig program.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from backend.workflows.teach import scripted_teach_program, teach_program
from sim.tasks import TASKS
from studio.ui import forms

if TYPE_CHECKING:
    from backend.rig.programs import ProgramHandle
    from backend.rig.snapshot import Snapshot
    from studio.ui.protocols import UiSession


DEFAULT_TASK, DEFAULT_SEED = "FlatHandleOpen", 1


class TeachPanel:
    def __init__(self, session: UiSession) -> None:
        self.session = session
        gui = session.gui
        gui.add_markdown(
            "Reset the task, then **Record** and drag the handle in the 3-D view "
            "(the twin's hand pulls the tool through a spring). Recording starts once the "
            "tool moved 5 mm."
        )
        self.task = gui.add_dropdown("Task", tuple(TASKS), initial_value=DEFAULT_TASK)
        # the defaults must work for a newcomer: the scripted human fails FlatHandleOpen's
        # seed 0 ("door not open in time") and succeeds at seed 1 (61 steps, measured)
        self.seed = forms.integer_field(gui, "Seed", DEFAULT_SEED, 0, forms.MAX_SEED)
        self.error = forms.InlineError(gui)
        self.reset = gui.add_button("Reset task", icon=None)
        with gui.add_folder("Freedrive and hand"):
            self.fd_on = gui.add_button("Freedrive on")
            self.fd_off = gui.add_button("Freedrive off")
            self.snap_handle = gui.add_button("Handle to tool")
            self.let_go = gui.add_button("Let go of the hand")
        self.record = gui.add_button("Record", color="red")
        self.stop = gui.add_button("Stop", visible=False)
        # the operator's verdict with the Stop: the outcome on hardware, an override of
        # the twin's check (recorded as such)
        self.stop_ok = gui.add_button("Stop: success", color="green", visible=False)
        self.stop_fail = gui.add_button("Stop: failure", color="orange", visible=False)
        self.scripted = gui.add_button("Scripted demo (virtual human)")
        self.discard_reason = gui.add_dropdown(
            "Discard reason", ("human error", "force error", "other"), initial_value="human error"
        )
        self.discard = gui.add_button("Discard last demo", color="gray", disabled=True)
        self.result = gui.add_markdown("")
        self.drag_note = gui.add_markdown("")
        self._handle: ProgramHandle | None = None  # the teach program running
        self._last_episode: int | None = None
        self._shown: bool | None = None
        self.reset.on_click(lambda _: self._reset())
        self.fd_on.on_click(lambda _: self._freedrive(True))
        self.fd_off.on_click(lambda _: self._freedrive(False))
        self.snap_handle.on_click(lambda _: self.handle_to_tool())
        self.let_go.on_click(lambda _: self._let_go())
        self.record.on_click(lambda _: self._record(scripted=False))
        self.scripted.on_click(lambda _: self._record(scripted=True))
        self.stop.on_click(lambda _: self._finish(None))
        self.stop_ok.on_click(lambda _: self._finish("success"))
        self.stop_fail.on_click(lambda _: self._finish("failure"))
        self.discard.on_click(lambda _: self._discard())

    # ------------------------------------------------------------ form
    def _form(self) -> tuple[str, int]:
        task = forms.task_name(self.task.value)
        seed = forms.whole_number("Seed", self.seed.value, 0, forms.MAX_SEED)
        return task, seed

    def _reset(self) -> None:
        try:
            task, seed = self._form()
        except forms.FormError as exc:
            self.error.show(str(exc))
            return
        self.error.clear()
        if self.session.require_control("reset the scene"):
            self.session.command(
                "reset",
                task=task,
                seed=seed,
                title="Reset",
                on_done=lambda _: self.handle_to_tool(),
            )

    def _freedrive(self, on: bool) -> None:
        if self.session.require_control("switch freedrive"):
            self.session.command("freedrive", on=on, title="Freedrive")

    def _let_go(self) -> None:
        if self.session.require_control("move the hand"):
            self.handle_to_tool()
            self.session.command("hand_target", pos=None, title="Hand")

    def handle_to_tool(self) -> None:
        if self.session.hand is not None:
            self.session.hand.to_tool()

    # ------------------------------------------------------------ the handle
    def hand_target(self, _snap: Any) -> tuple[np.ndarray, np.ndarray] | None:
        """The teach program's ``hand``: this tab's handle pose (read in the rig thread)."""
        hand = self.session.hand
        return None if hand is None else hand.pose

    def on_drag(self) -> None:
        """The lease holder dragged this tab's handle (see :mod:`studio.ui.hand`)."""
        s = self.session
        if s.rig.program is not None or s.hand is None:
            return  # the teach program reads the handle itself
        pos, quat = s.hand.pose
        s.command("hand_target", pos=pos.tolist(), quat=quat.tolist(), title="Hand")

    def drag_refused(self, count: int) -> None:
        """A drag in this tab, which does not hold the lease, moved nothing."""
        self.drag_note.content = (
            f"**Drag refused** ({count}): this browser does not hold control; "
            "the handle went back to the tool and the arm did not move."
        )

    # ------------------------------------------------------------ recording
    def _record(self, scripted: bool) -> None:
        try:
            task, seed = self._form()
        except forms.FormError as exc:
            self.error.show(str(exc))
            return
        self.error.clear()
        s = self.session
        if not s.require_control("teach"):
            return
        if scripted:
            handle = s.run_program(scripted_teach_program, task, seed, name="teach (scripted)")
        else:
            self.handle_to_tool()
            hand = self.hand_target if s.rig.kind == "twin" else None
            handle = s.run_program(teach_program, task, seed=seed, hand=hand, name="teach")
        if handle is not None:
            self._handle = handle
            self.result.content = f"Teaching {task} (seed {seed}) ..."

    def _finish(self, outcome: str | None) -> None:
        """Stop (keep the demo), perhaps with a verdict: the rig command ``finish``, as
        ``POST /rig/program/finish`` sends it."""
        if self.session.require_control("stop the demo"):
            reason = "the operator judged it failed" if outcome == "failure" else None
            self.session.command("finish", title="Stop", outcome=outcome, reason=reason)

    def _discard(self) -> None:
        if self._last_episode is None:
            return
        reason = self.session.discard_episode(self._last_episode, self.discard_reason.value)
        if reason is None:
            return
        self.result.content = f"Demo {self._last_episode} discarded ({reason})."
        self._last_episode = None
        self.discard.disabled = True

    def tick(self, snap: Snapshot) -> None:
        h = self._handle
        running = h is not None and not h.done()
        if running != self._shown:
            self._shown = running
            self.record.visible = not running
            self.scripted.disabled = running
            self.stop.visible = self.stop_ok.visible = self.stop_fail.visible = running
        if h is not None and h.done():
            self._handle = None
            self._finished(h)

    def _finished(self, h: Any) -> None:
        if h.status == "succeeded" and h.result is not None:
            r = h.result
            self._last_episode = r.episode_id
            if r.episode_id is None:
                self.result.content = "No demo recorded: the tool never moved 5 mm."
            else:
                why = f" ({r.reason})" if r.reason else ""
                self.result.content = (
                    f"Raw demo **{r.episode_id}**: {r.steps} steps, {r.outcome}{why}."
                )
            self.discard.disabled = r.episode_id is None
        else:
            err = h.error or h.cancel_reason
            self.result.content = f"Teaching {h.status}: {err}"
        self.session.app.broadcast_refresh("episodes")
