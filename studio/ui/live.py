"""The Live view (shared by every browser): wrist and STS images, the wrench plot, status.

Built once on the server GUI, in its own dockable panel so it stays visible whatever
tab the operator is on. :meth:`LivePanel.tick` runs in the UI loop (10 Hz) inside
``server.atomic()``: new images, the rolling plot of F~x, F~y, F~z, tau_z (unscaled
marker units; drawn as 0 while the STS is in visual mode, where it is not measured) and the contact flag over the last
:data:`WINDOW` ticks, and a status block (rig, task, freedrive, STS mode, recording,
program, lease holder, fault, UI tick time). The STS view carries the contact cue: on
the twin, a red frame drawn round the STS image (and "CONTACT" in its heading) while the
finger touches the handle (the twin's truth), which is what an operator at the real
rig sees through the sensor's skin; nowhere else claims to show contact.
"""

from __future__ import annotations

from collections import deque
from typing import TYPE_CHECKING, Any

import numpy as np

from sim.contract import IMAGE_SHAPE

if TYPE_CHECKING:
    from backend.rig.snapshot import Snapshot

WINDOW = 100  # ticks shown in the rolling plot (10 s at 10 Hz)
_BLANK = np.zeros(IMAGE_SHAPE, np.uint8)
_SCALES = {"x": {"time": False}, "flag": {"auto": False, "range": (0.0, 1.2)}}
_SERIES = (
    {"label": "UI time (s)"},
    {"label": "F~x", "stroke": "#e6194b", "width": 1.5},
    {"label": "F~y", "stroke": "#3cb44b", "width": 1.5},
    {"label": "F~z", "stroke": "#4363d8", "width": 1.5},
    {"label": "tau_z", "stroke": "#f58231", "width": 1.5},
    {"label": "contact", "stroke": "#000000", "width": 1, "scale": "flag"},
)


CUE_RGB = np.array([230, 25, 25], np.uint8)


def touching(snap: Snapshot) -> bool:
    """Whether the STS view should show the contact cue: the twin's finger-handle contact
    (ground truth), or, without truth, the tactile contact flag."""
    if snap.truth is not None:
        return bool(snap.truth.get("handle_contact", snap.truth.get("contact", False)))
    return bool(snap.contact)


def with_cue(image: np.ndarray, width: int = 5) -> np.ndarray:
    """A copy of ``image`` (H, W, 3) uint8 with a red frame ``width`` px wide."""
    out = image.copy()
    out[:width], out[-width:], out[:, :width], out[:, -width:] = CUE_RGB, CUE_RGB, CUE_RGB, CUE_RGB
    return out


def status_markdown(snap: Snapshot, tick_ms: float | None) -> str:
    lease = snap.lease or {}
    holder = lease.get("holder") or "nobody (watching only)"
    rec = snap.recording
    prog = snap.program
    lines = [
        f"**Rig** {snap.kind} · {'real time' if snap.realtime else 'fast'} · "
        f"t {snap.t:.1f} s · tick {snap.tick_ms:.0f} ms",
        f"**Task** {snap.task or '-'} (seed {snap.seed if snap.seed is not None else '-'}) · "
        f"freedrive **{'on' if snap.freedrive else 'off'}**",
        f"**STS mode** {snap.sts_mode.upper()} · contact **{'yes' if snap.contact else 'no'}**",
        f"**Lease** {holder}",
        "**Recording** "
        + (f"episode {rec.get('episode_id')} ({rec.get('steps', 0)} steps)" if rec else "no"),
        "**Program** "
        + (
            f"{prog.get('name')}: {prog.get('status')} {100 * prog.get('progress', 0):.0f}% "
            f"{prog.get('message', '')}"
            if prog
            else "none"
        ),
    ]
    if snap.fault:
        lines.append(f"<span style='color:#d33'>**FAULT** {snap.fault.get('reason')}</span>")
    else:
        lines.append("**Faults** none")
    if tick_ms is not None:
        lines.append(f"UI update {tick_ms:.1f} ms per tick")
    return "  \n".join(lines)


class LivePanel:
    """See the module docstring; ``gui`` is the server-wide GuiApi."""

    def __init__(self, gui: Any) -> None:
        self.panel = gui.add_panel()
        with self.panel.add_tab("Live"):
            self.mode = gui.add_markdown("**STS: -**")
            self.wrist = gui.add_image(_BLANK, label="wrist camera", format="jpeg")
            self.sts = gui.add_image(_BLANK, label="STS", format="jpeg")
            self.plot = gui.add_uplot(
                self._empty(),
                _SERIES,
                title="F~ and contact (last 10 s)",
                scales=_SCALES,
                axes=(
                    {},
                    {"label": "F~ (unscaled)"},
                    {"scale": "flag", "side": 1, "label": "contact"},
                ),
                # uPlot's live legend shows the value under a hovering cursor, "--"
                # otherwise; the current values are in the line below the plot
                legend={"live": False},
                # room above the top tick's label (viser's default top padding is 0)
                padding=(14, 24, 0, 0),
                aspect=1.6,
            )
            self.values = gui.add_markdown("")
            self.status = gui.add_markdown("waiting for the rig")
        self.panel.dock_left()
        self.panel.set_width(340)
        self._t: deque[float] = deque(maxlen=WINDOW)
        self._w: deque[np.ndarray] = deque(maxlen=WINDOW)
        self._c: deque[float] = deque(maxlen=WINDOW)
        self._last_status = ""
        self._last_values = ""
        self._last_mode = ""
        self._last_images_seq = -1
        self._t0: float | None = None

    @staticmethod
    def _empty() -> tuple[np.ndarray, ...]:
        return tuple(np.zeros(2) for _ in _SERIES)

    def tick(self, snap: Snapshot, tick_ms: float | None) -> None:
        if snap.images and snap.seq != self._last_images_seq:
            self._last_images_seq = snap.seq
            if "wrist" in snap.images:
                self.wrist.image = snap.images["wrist"]
            if "sts" in snap.images:
                sts = snap.images["sts"]
                self.sts.image = with_cue(sts) if touching(snap) else sts
        mode = f"**STS: {snap.sts_mode.upper()}** " + (
            "(LEDs on: tactile wrench F~)" if snap.sts_mode == "tactile" else "(sees through)"
        )
        if touching(snap):
            mode += " <span style='color:#e61919'>**● CONTACT**</span>"
        if mode != self._last_mode:
            self._last_mode = mode
            self.mode.content = mode
        # F~ is measured in tactile mode only; 0 otherwise (uPlot's ranges break on NaN)
        w = snap.wrench if snap.wrench is not None else np.zeros(4)
        if self._t0 is None:
            self._t0 = snap.wall_time
        self._t.append(snap.wall_time - self._t0)  # the robot clock restarts on a reset
        self._w.append(np.asarray(w, float))
        self._c.append(1.0 if snap.contact else 0.0)
        t = np.asarray(self._t)
        if len(t) >= 2:
            ws = np.asarray(self._w)
            self.plot.data = (t, ws[:, 0], ws[:, 1], ws[:, 2], ws[:, 3], np.asarray(self._c))
        values = (
            "now: "
            + " · ".join(
                f"{name} {v:+.2f}"
                for name, v in zip((r"F\~x", r"F\~y", r"F\~z", "tau_z"), w, strict=True)
            )
            + f" · contact {'yes' if snap.contact else 'no'}"
        )
        if snap.sts_mode != "tactile":
            values = (
                rf"now: F\~ not measured (visual mode) · contact {'yes' if snap.contact else 'no'}"
            )
        if values != self._last_values:
            self._last_values = values
            self.values.content = values
        status = status_markdown(snap, tick_ms)
        if status != self._last_status:
            self._last_status = status
            self.status.content = status
