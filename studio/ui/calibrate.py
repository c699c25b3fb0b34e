"""Calibrate tab: run the autonomous calibration, look at the fits, accept or reject.

The run is :func:`backend.workflows.calibration_run.calibration_program` (presses, shears and
twists against a fixed object) with the counts from the form; a progress bar follows it.
When it ends, each axis's scatter-and-fit plot (PNG from the workflow) is shown with the
fit report; **Accept** stores it as a new calibration version and makes it the active
one (force matching uses it), **Reject** stores it inactive, for the record.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import cv2
import numpy as np

from backend.workflows.calibration_run import (
    MAX_PRESSES,
    MAX_SHEAR_SETS,
    MAX_TWIST_SETS,
    CalibrationRunConfig,
    calibration_program,
    store_calibration,
)
from sim.configs import ConfigError
from studio.ui import forms

if TYPE_CHECKING:
    from backend.rig.snapshot import Snapshot
    from studio.ui.protocols import UiSession


def _png(data: bytes) -> np.ndarray:
    img = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
    if img is None:
        raise ValueError("a calibration plot is not a readable PNG")
    return cv2.cvtColor(img, cv2.COLOR_BGR2RGB)


class CalibratePanel:
    def __init__(self, session: UiSession) -> None:
        self.session = session
        gui = session.gui
        d = CalibrationRunConfig()
        gui.add_markdown("Presses, shears and twists against the fixed calibration object.")
        self.seed = forms.integer_field(gui, "Seed", d.seed, 0, forms.MAX_SEED)
        self.presses = forms.integer_field(gui, "Presses", d.presses, 1, MAX_PRESSES)
        self.shears = forms.integer_field(gui, "Shear sets", d.shear_sets, 1, MAX_SHEAR_SETS)
        self.twists = forms.integer_field(gui, "Twist sets", d.twist_sets, 1, MAX_TWIST_SETS)
        self.error = forms.InlineError(gui)
        self.run = gui.add_button("Run calibration", color="green")
        self.progress = gui.add_progress_bar(0.0, animated=False)
        self.message = gui.add_markdown("")
        self.report = gui.add_markdown("")
        self.plots_folder = gui.add_folder("Scatter and fit per axis")
        self.accept = gui.add_button("Accept (make active)", color="green", disabled=True)
        self.reject = gui.add_button("Reject", color="gray", disabled=True)
        self._handle: Any = None
        self._run_result: Any = None
        self._plots: list[Any] = []
        self.run.on_click(lambda _: self._start())
        self.accept.on_click(lambda _: self._decide(True))
        self.reject.on_click(lambda _: self._decide(False))

    def config(self) -> CalibrationRunConfig:
        try:
            return CalibrationRunConfig(
                seed=forms.whole_number("Seed", self.seed.value, 0, forms.MAX_SEED),
                presses=forms.whole_number("Presses", self.presses.value, 1, MAX_PRESSES),
                shear_sets=forms.whole_number("Shear sets", self.shears.value, 1, MAX_SHEAR_SETS),
                twist_sets=forms.whole_number("Twist sets", self.twists.value, 1, MAX_TWIST_SETS),
            )
        except ConfigError as exc:
            raise forms.FormError(str(exc)) from None

    def _start(self) -> None:
        try:
            cfg = self.config()
        except forms.FormError as exc:
            self.error.show(str(exc))
            return
        self.error.clear()
        s = self.session
        if not s.require_control("calibrate"):
            return
        handle = s.run_program(calibration_program, cfg, name="calibrate")
        if handle is not None:
            self._handle = handle
            self._run_result = None
            self.accept.disabled = self.reject.disabled = True
            self.progress.value = 0.0
            self.message.content = "calibrating ..."

    def _decide(self, accept: bool) -> None:
        run = self._run_result
        if run is None:
            return
        try:
            cal_id = store_calibration(self.session.store, run, accept)
        except Exception as exc:
            self.session.error(exc, "Storing the calibration failed")
            return
        self._run_result = None
        self.accept.disabled = self.reject.disabled = True
        word = "accepted and active" if accept else "rejected (stored inactive)"
        self.message.content = f"Calibration {cal_id} {word}."
        self.session.app.broadcast_refresh("calibrations")

    def tick(self, snap: Snapshot) -> None:
        h = self._handle
        if h is None:
            return
        pct = 100.0 * h.progress
        if abs(self.progress.value - pct) >= 0.5:
            self.progress.value = pct
            self.message.content = h.message or "calibrating ..."
        if h.done():
            self._handle = None
            self._finished(h)

    def _finished(self, h: Any) -> None:
        if h.status != "succeeded" or h.result is None:
            self.message.content = f"Calibration {h.status}: {h.error or h.cancel_reason}"
            return
        run = h.result
        self._run_result = run
        self.progress.value = 100.0
        for handle in self._plots:
            handle.remove()
        self._plots = []
        with self.plots_folder:
            for name, data in sorted(run.plots.items()):
                self._plots.append(self.session.gui.add_image(_png(data), label=name, format="png"))
        report = run.report()
        rows = ["| axis | fit | slope | R² | samples |", "|---|---|---|---|---|"]
        for axis, fit in report.items():
            slope = fit.get("slope")
            slope_s = f"{slope:.4g}" if isinstance(slope, int | float) else "-"
            samples = f"{fit.get('n')}"
            if fit.get("saturated"):  # the deepest presses read flat: the range ends there
                samples += (
                    f" ({fit['saturated']} saturated beyond {1e3 * fit['e_range'][1]:.1f} mm)"
                )
            rows.append(f"| {axis} | {fit.get('kind')} | {slope_s} | {fit.get('r2')} | {samples} |")
        self.report.content = "\n".join(rows)
        self.message.content = "Done: look at the fits, then accept or reject."
        self.accept.disabled = self.reject.disabled = False
