"""Replay tab: choose a raw demo, force matching on/off, start; the Mode switch.

The replay is :func:`backend.workflows.replay.replay_program` with ``labels="operator"``:
the STS starts in visual mode and the program polls this tab's switch every period; the
big **Mode switch** button (or the hotkey **M**, a viser command-palette hotkey, active
whenever the page has focus and no text field is being typed in) switches the sensor to
tactile at that step, which is stored as the mode label from that step on. So that a
person can hit it, the replay runs on the twin at a chosen speed (0.25x to 1x; the robot
always runs in real time) after a count-in, the Live STS view shows a contact cue, and
the press goes straight to the program (a flag it reads every period): the panel shows
the step the press landed at and how long after the press that step began. Force
matching uses the active calibration. Afterwards: keep, or discard with a reason
(``store.delete_episode`` with ``discarded: force error|human error|other``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from backend import store as st
from backend.workflows.replay import MAX_COUNT_IN_S, RawDemo, replay_program
from backend.workflows.service import matching_calibration
from studio.ui import forms

if TYPE_CHECKING:
    from backend.rig.snapshot import Snapshot
    from studio.ui.protocols import UiSession

HOTKEY = "M"
SPEEDS = {"0.25x": 0.25, "0.5x": 0.5, "1x": 1.0}  # replay speed on the twin
NO_DEMOS = "(no raw demos yet: teach one)"


def raw_demo_options(store: st.Store, limit: int = 200) -> tuple[str, ...]:
    page = st.list_episodes(store, kind="raw", status="complete", limit=limit)
    return tuple(
        f"#{e.id} {e.task} seed {e.seed} · {e.outcome} · {e.step_count} steps" for e in page.items
    ) or (NO_DEMOS,)


class ReplayPanel:
    def __init__(self, session: UiSession) -> None:
        self.session = session
        gui = session.gui
        options = raw_demo_options(session.store)
        self.demo = gui.add_dropdown("Raw demo", options, initial_value=options[0])
        self.refresh = gui.add_button("Refresh list")
        self.matching = gui.add_checkbox("Force matching (active calibration)", False)
        self.speed = gui.add_dropdown("Replay speed (twin)", tuple(SPEEDS), initial_value="0.5x")
        self.count_in = forms.integer_field(gui, "Count-in (s)", 3, 0, int(MAX_COUNT_IN_S))
        self.error = forms.InlineError(gui)
        self.start = gui.add_button("Start replay", color="green")
        self.switch = gui.add_button(
            "MODE SWITCH  (visual → tactile)  [M]", color="red", icon=None, disabled=True
        )
        gui.add_markdown(
            f"Press **Mode switch** (or the key **{HOTKEY}**) when the finger touches."
        )
        self.label = gui.add_markdown("Label: -")
        self.result = gui.add_markdown("")
        self.reason = gui.add_dropdown(
            "Discard reason", ("force error", "human error", "other"), initial_value="force error"
        )
        self.keep = gui.add_button("Keep", disabled=True)
        self.discard = gui.add_button("Discard", color="gray", disabled=True)
        self.command = gui.add_command(
            "Mode switch", description="switch the STS to tactile (replay)", hotkey=HOTKEY
        )
        self._handle: Any = None
        self._episode: int | None = None
        self._switched_at: int | None = None
        self.latency_ms: float | None = None  # press reached the rig -> its step began
        #: wall clock (time.time()) of the last press's arrival and of its step's start
        self.press_wall: tuple[float, float] | None = None
        self._shown: Any = None
        self.refresh.on_click(lambda _: self.on_store_changed("episodes"))
        self.start.on_click(lambda _: self._start())
        self.switch.on_click(lambda _: self.press())
        self.command.on_trigger(lambda _: self.press())
        self.keep.on_click(lambda _: self._keep())
        self.discard.on_click(lambda _: self._discard())

    def on_store_changed(self, what: str) -> None:
        if what != "episodes":
            return
        options = raw_demo_options(self.session.store)
        current = self.demo.value
        self.demo.options = options
        if current in options:
            self.demo.value = current

    # ------------------------------------------------------------ start
    def _start(self) -> None:
        s = self.session
        try:
            episode_id = forms.option_id("Raw demo", self.demo.value, "teach a raw demo first")
            raw = RawDemo.from_store(s.store, episode_id)
            cal, cal_id = matching_calibration(s.store, bool(self.matching.value))
            speed = SPEEDS[forms.choice("Replay speed", self.speed.value, SPEEDS)]
            if speed != 1.0 and s.rig.kind != "twin":
                raise forms.FormError(
                    f"Replay speed: the {s.rig.kind} robot replays in real time; choose 1x"
                )
            count_in = forms.whole_number(
                "Count-in (s)", self.count_in.value, 0, int(MAX_COUNT_IN_S)
            )
        except (forms.FormError, ValueError, st.StoreError) as exc:
            self.error.show(str(exc))
            return
        self.error.clear()
        if not s.require_control("replay"):
            return
        self._switched_at = None
        self.latency_ms = self.press_wall = None
        handle = s.run_program(
            replay_program,
            raw,
            calibration=cal,
            calibration_id=cal_id,
            labels="operator",  # the Mode switch arrives as the rig command mode_switch
            speed=speed,
            count_in_s=float(count_in),
            name="replay",
        )
        if handle is not None:
            self._handle = handle
            self._episode = None
            self.keep.disabled = self.discard.disabled = True
            how = "force-matched" if cal is not None else "raw poses"
            self.result.content = f"Replaying demo {episode_id} ({how}) ..."

    def press(self) -> None:
        """The Mode switch (button or hotkey)."""
        s = self.session
        h = self._handle
        if h is None or h.done():
            s.notify("Mode switch", "no replay is running in this browser")
            return
        if not s.require_control("switch the sensor mode"):
            return
        if self._switched_at is not None:
            s.notify("Mode switch", f"already switched at step {self._switched_at}")
            return
        # the same rig command as POST /rig/mode-switch: the lease is checked again there
        s.command("mode_switch", title="Mode switch")

    def _track_switch(self, h: Any) -> None:
        """Where this browser's replay's press landed (the rig thread records it)."""
        press = h.operator.switch
        if press is not None and self._switched_at is None:
            self._switched_at = press.step
            self.latency_ms = press.latency_ms
            self.press_wall = (
                press.arrived_wall,
                press.arrived_wall + (press.latency_ms or 0) / 1e3,
            )

    # ------------------------------------------------------------ after
    def _keep(self) -> None:
        if self._episode is not None:
            self.result.content += "  \nKept."
        self.keep.disabled = self.discard.disabled = True

    def _discard(self) -> None:
        if self._episode is None:
            return
        reason = self.session.discard_episode(self._episode, self.reason.value)
        if reason is None:
            return
        self.result.content = f"Replay {self._episode} discarded ({reason})."
        self.keep.disabled = self.discard.disabled = True
        self._episode = None

    def tick(self, snap: Snapshot) -> None:
        h = self._handle
        running = h is not None and not h.done()
        mine = running and snap.program is not None
        if running:
            self._track_switch(h)
        if mine:
            prog = snap.program or {}
            label = f"Label now: **{snap.sts_mode.upper()}** · {prog.get('message', '')}"
            if self._switched_at is not None:
                label += f"  \n**Press landed at step {self._switched_at}**" + (
                    f" ({self.latency_ms:.0f} ms after it reached the studio)"
                    if self.latency_ms is not None
                    else ""
                )
        else:
            label = "Label: - (no replay running)"
        shown = (running, label)
        if shown != self._shown:
            self._shown = shown
            self.switch.disabled = not running
            self.start.disabled = running
            self.label.content = label
        if h is not None and h.done():
            self._handle = None
            self._track_switch(h)
            self._finished(h)

    def _finished(self, h: Any) -> None:
        if h.status == "succeeded" and h.result is not None:
            r = h.result
            self._episode = r.episode_id
            why = f" ({r.reason})" if r.reason else ""
            at = f"step {r.switch_step}" if r.switch_step is not None else "never"
            self.result.content = (
                f"Replay **{r.episode_id}**: {r.outcome}{why}; mode switch at {at}. "
                "Keep it or discard it with a reason."
            )
            self.keep.disabled = self.discard.disabled = False
        else:
            self.result.content = f"Replay {h.status}: {h.error or h.cancel_reason}"
        self.session.app.broadcast_refresh("episodes")
