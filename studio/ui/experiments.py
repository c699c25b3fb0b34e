"""Experiments tab: an experiment grid's cells with status and progress, its results
table, the paper's comparisons and figures, and a way from a cell to its rollouts.

Experiments are run by ``sts-studio experiment run`` (or its job, from anywhere that
shares the data folder); this tab follows them from the store, polled every two seconds:
the newest run of the chosen experiment (its status, progress and a Cancel), one row per
cell (status, progress, success, model, job; a failed cell's error), and once no cell is
running the report: success per group with its 95 % interval, the effects (FM, STS, mode
switching) and the figures. **Open in Review** opens a cell's rollout episode there.
"""

from __future__ import annotations

import html
import time
from typing import TYPE_CHECKING, Any

import cv2
import numpy as np

from backend import store as st

if TYPE_CHECKING:
    from backend.rig.snapshot import Snapshot
    from studio.ui.protocols import UiSession

NO_EXPERIMENTS = "(no experiments yet: run sts-studio experiment run --preset smoke)"
NO_ROLLOUTS = "(no rollouts yet)"
POLL_S = 2.0


def experiment_names(store: st.Store) -> tuple[str, ...]:
    from models.experiments.run import experiment_jobs

    names: list[str] = []
    for job in experiment_jobs(store):
        name = (job.config or {}).get("spec", {}).get("name")
        if name and name not in names:
            names.append(name)
    return tuple(names)


def _pct(x: Any) -> str:
    return "–" if x is None else f"{100 * float(x):.0f}%"


def _axes(c: dict[str, Any]) -> str:
    return f"{c['task']} · {c['variant']} · {c['observations']} · {c['mode']} · {c['demos']} demos"


def cells_table(rows: list[dict[str, Any]], jobs: dict[int, st.Job]) -> str:
    """One row per cell, narrow enough for the side panel."""
    lines = ["| cell | status | success | model |", "|---|---|---|---|"]
    for c in rows:
        job = jobs.get(c["job_id"]) if c["job_id"] is not None else None
        status = c["status"]
        if status == "running" and job is not None:
            status = f"running {100 * float(job.progress or 0):.0f}%"
        if status == "failed":
            status = f"**failed**: {html.escape(str(c['error'] or ''))[:160]}"
        job_ref = f" (job {c['job_id']})" if c["job_id"] is not None else ""
        lines.append(
            f"| {_axes(c)} · seed {c['seed']}{job_ref} | {status} | "
            f"{_pct(c['success_rate'])} | {c['model_id'] or '–'} |"
        )
    return "\n".join(lines)


def groups_table(report: dict[str, Any]) -> str:
    """Success per group over its seeds, then the paper's comparisons."""
    lines = ["| group | seeds | success | 95 % CI |", "|---|---|---|---|"]
    for g in report["groups"]:
        ci = "–" if g["ci95"] is None else f"±{100 * g['ci95']:.0f}"
        lines.append(f"| {_axes(g)} | {g['seeds']} | {_pct(g['mean'])} | {ci} |")
    effects = []
    for name, label in (
        ("fm", "FM − no-FM"),
        ("sts", "with STS − without"),
        ("mode_switch", "switching − best fixed mode"),
    ):
        e = report["effects"].get(name)
        if e is not None:
            per = ", ".join(f"{t} {100 * d:+.0f}" for t, d in e["per_task"].items())
            effects.append(f"- **{label}**: {100 * e['mean']:+.1f} points ({per})")
    return "\n".join([*lines, "", *effects])


def _png(path: str) -> np.ndarray | None:
    img = cv2.imread(path, cv2.IMREAD_COLOR)
    return None if img is None else cv2.cvtColor(img, cv2.COLOR_BGR2RGB)


class ExperimentsPanel:
    def __init__(self, session: UiSession) -> None:
        self.session = session
        gui = session.gui
        from models.experiments.executors import EXECUTORS
        from models.experiments.spec import PRESETS

        with gui.add_folder("Run a preset", expand_by_default=False):
            self.preset = gui.add_dropdown("Preset", tuple(PRESETS), initial_value="smoke")
            self.preset_about = gui.add_markdown(PRESETS["smoke"].description)
            self.executor = gui.add_dropdown("Executor", EXECUTORS, initial_value="local")
            self.run = gui.add_button("Run experiment", color="green")
            self.run_error = gui.add_markdown("")
        names = experiment_names(session.store) or (NO_EXPERIMENTS,)
        self.experiment = gui.add_dropdown("Experiment", names, initial_value=names[0])
        self.refresh = gui.add_button("Refresh experiments")
        self.status = gui.add_markdown("")
        self.progress = gui.add_progress_bar(0.0)
        self.cancel = gui.add_button("Cancel experiment", color="red", disabled=True)
        self.cells = gui.add_markdown("")
        with gui.add_folder("Results"):
            self.results = gui.add_markdown("")
            self.figures_folder = gui.add_folder("Figures")
        with gui.add_folder("Rollouts of a cell"):
            self.rollout = gui.add_dropdown("Rollout", (NO_ROLLOUTS,), initial_value=NO_ROLLOUTS)
            self.open = gui.add_button("Open in Review")
        self._figures: list[Any] = []
        self._last_poll = 0.0
        self._key: tuple | None = None
        self._report_key: tuple | None = None
        self._run_id: int | None = None
        self.refresh.on_click(lambda _: self.refresh_list())
        self.experiment.on_update(lambda e: self.poll(force=True) if e.client else None)
        self.cancel.on_click(lambda _: self._cancel())
        self.open.on_click(lambda _: self._open())
        self.run.on_click(lambda _: self._run())
        self.preset.on_update(
            lambda _: setattr(self.preset_about, "content", PRESETS[self.preset.value].description)
        )
        self.poll(force=True)

    # ------------------------------------------------------------ actions
    def refresh_list(self) -> None:
        names = experiment_names(self.session.store) or (NO_EXPERIMENTS,)
        current = self.experiment.value
        self.experiment.options = names
        self.experiment.value = current if current in names else names[0]
        self.poll(force=True)

    def _run(self) -> None:
        from studio.ui.jobs_view import launcher_for, not_available

        launch = launcher_for(self.session, "experiment")
        if launch is None:
            self.run_error.content = (
                f"**Not available**: {not_available(self.session, 'experiment')}"
            )
            return
        try:
            job = launch(
                self.session.store,
                {"preset": str(self.preset.value), "executor": str(self.executor.value)},
            )
        except Exception as exc:
            self.run_error.content = f"**Not started**: {html.escape(str(exc))}"
            return
        self.run_error.content = ""
        name = job.config["spec"]["name"]
        self.session.notify("Experiment", f"{name}: started as job {job.id}")
        self.refresh_list()
        if name in self.experiment.options:
            self.experiment.value = name
        self.poll(force=True)

    def _cancel(self) -> None:
        if self._run_id is None:
            return
        try:
            st.request_cancel(self.session.store, job_id=self._run_id)
        except st.StoreError as exc:
            self.session.error(exc, "Cancel failed")
            return
        self.session.notify("Experiment", f"run {self._run_id}: cancel requested")

    def _open(self) -> None:
        value = str(self.rollout.value)
        if not value.startswith("#"):
            self.session.notify("Open in Review", "this cell has no rollouts yet")
            return
        episode_id = int(value[1:].split()[0])
        open_episode = getattr(self.session.panels.get("review"), "open", None)
        if open_episode is None:
            return
        open_episode(episode_id)
        self.session.notify("Open in Review", f"episode {episode_id} is open in the Review tab")

    # ------------------------------------------------------------ following
    def poll(self, force: bool = False) -> None:
        from models.experiments.report import build_report, cell_rows
        from models.experiments.run import cell_jobs, experiment_jobs
        from models.experiments.spec import ExperimentSpec
        from models.request import RequestError

        now = time.monotonic()
        if not force and now - self._last_poll < POLL_S:
            return
        self._last_poll = now
        name = str(self.experiment.value)
        store = self.session.store
        runs = experiment_jobs(store, name) if name != NO_EXPERIMENTS else []
        if not runs:
            self.status.content = "" if name == NO_EXPERIMENTS else f"no runs of {name}"
            return
        run = runs[0]
        self._run_id = run.id
        try:
            spec = ExperimentSpec.from_dict(run.config["spec"])
        except RequestError as exc:
            self.status.content = f"run {run.id}: its spec no longer reads: {exc}"
            return
        jobs = cell_jobs(store, name)
        rows = cell_rows(spec, jobs)
        by_id = {j.id: j for j in jobs.values()}
        key = (
            run.id,
            run.status,
            run.progress,
            run.message,
            tuple((j.id, j.status, j.progress) for j in jobs.values()),
        )
        if key == self._key and not force:
            return
        self._key = key
        self.status.content = (
            f"**{name}** run {run.id} ({run.config.get('executor')}): **{run.status}** · "
            f"{run.message} · {len(rows)} cells"
        )
        self.progress.value = 100.0 * float(run.progress or 0.0)
        self.cancel.disabled = run.status not in ("queued", "running")
        self.cells.content = cells_table(rows, by_id)
        options = tuple(
            f"#{e} {c['task']} {c['variant']} {c['observations']} {c['mode']} seed {c['seed']}"
            for c in rows
            for e in c["rollout_episodes"]
            if e is not None
        ) or (NO_ROLLOUTS,)
        if tuple(self.rollout.options) != options:
            current = self.rollout.value
            self.rollout.options = options
            self.rollout.value = current if current in options else options[0]
        busy = any(c["status"] in ("queued", "running") for c in rows)
        report_key = (run.id, tuple((c["job_id"], c["status"]) for c in rows))
        if busy or report_key == self._report_key:
            return
        self._report_key = report_key
        report = build_report(store, spec, jobs, data_dir=self.session.app.data_dir)
        self.results.content = groups_table(report)
        for handle in self._figures:
            handle.remove()
        self._figures = []
        with self.figures_folder:
            for fig, path in report["figures"].items():
                img = _png(path)
                if img is not None:
                    self._figures.append(self.session.gui.add_image(img, label=fig, format="png"))

    def on_store_changed(self, what: str) -> None:
        if what in ("jobs", "experiments"):
            self.refresh_list()

    def tick(self, snap: Snapshot) -> None:
        self.poll()
