"""Review tab, after "Save matches as a dataset": export a dataset as LeRobot v3.0 or robomimic.

The form (dataset, format, optional name) is checked first: the dataset must exist and
the output name be free under ``<data>/exports``; then the studio's ``export`` job
launcher starts the job, followed below (status, progress, cancel, log tail) and, when
it succeeds, the folder or file written with its size.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from backend import store as st
from backend.interop.requests import ExportRequest
from studio.ui import forms
from studio.ui.jobs_view import JobWatcher, launcher_for, not_available
from studio.ui.train import NO_DATASETS, dataset_options

if TYPE_CHECKING:
    from studio.ui.protocols import UiSession

KIND = "export"
FORMATS = ("lerobot", "robomimic")


class DatasetExport:
    def __init__(self, session: UiSession) -> None:
        self.session = session
        gui = session.gui
        with gui.add_folder("Export a dataset"):
            options = dataset_options(session.store)
            self.dataset = gui.add_dropdown("Dataset to export", options, initial_value=options[0])
            self.format = gui.add_dropdown("Export format", FORMATS, initial_value=FORMATS[0])
            self.name = gui.add_text("Export name", "", hint="default <dataset>-<format>")
            self.start = gui.add_button("Export dataset")
            self.error = forms.InlineError(gui)
            self.watch = JobWatcher(session, KIND, self._render)
            self.done = gui.add_markdown("")
        self.start.on_click(lambda _: self.launch())

    def request(self) -> ExportRequest:
        """The checked request, or FormError saying what to fix."""
        dataset = str(self.dataset.value)
        if dataset == NO_DATASETS:
            raise forms.FormError("Dataset to export: save a dataset first")
        name = self.name.value.strip() or None
        try:
            fmt = forms.choice("Export format", self.format.value, FORMATS)
            req = ExportRequest.from_config({"dataset": dataset, "format": fmt, "name": name})
            req.check(self.session.store, req.output_in(self.session.app.data_dir))
        except st.StoreError as exc:
            raise forms.FormError(str(exc)) from None
        return req

    def launch(self) -> None:
        launcher = launcher_for(self.session, KIND)
        try:
            req = self.request()
            if launcher is None:
                raise forms.FormError(not_available(self.session, KIND))
        except forms.FormError as exc:
            self.error.show(str(exc))
            return
        self.error.clear()
        config = {"dataset": req.dataset, "format": req.format}
        if req.name:
            config["name"] = req.name
        try:
            job = launcher(self.session.store, config)
        except st.StoreError as exc:
            self.error.show(f"not launched: {exc}")
            return
        self.session.notify("Export", f"job {job.id}: exporting {req.dataset!r} as {req.format}")
        self.watch.refresh_list(select=job.id)
        self.watch.poll(force=True)

    def _render(self, job: st.Job) -> None:
        result = job.result or {}
        if job.status == "succeeded" and result.get("path"):
            self.done.content = (
                f"exported {result['episodes']} episodes to `{result['path']}`"
                f" ({result['bytes'] / 1e6:.1f} MB, {result['seconds']} s)"
            )
        else:
            self.done.content = ""

    def refresh(self, select: str | None = None) -> None:
        """New dataset options; keep the choice, or pick ``select`` (a dataset just saved)."""
        current = str(self.dataset.value)
        options = dataset_options(self.session.store)
        self.dataset.options = options
        for want in (select, current):
            if want in options:
                self.dataset.value = want
                break

    def poll(self) -> None:
        self.watch.poll()
