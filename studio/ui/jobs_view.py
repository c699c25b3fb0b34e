"""What the Train and Evaluate tabs share: launching a job kind and following its jobs.

Jobs are created and started by the studio's job launchers (``studio.job_launchers``,
kind -> ``launch(store, config) -> Job``; the same ones ``POST /jobs`` offers). When a
kind has no launcher the tab says so and starts nothing. :class:`JobWatcher` follows
one job of a kind from the store (polled once a second): status, progress bar, message,
the tail of its log file, a cancel button (``store.request_cancel``), and a callback
that draws the job's result (loss curve, results table).
"""

from __future__ import annotations

import html
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

from backend import store as st

if TYPE_CHECKING:
    from studio.ui.protocols import UiSession

NO_JOBS = "(no jobs yet)"
LOG_LINES = 12
POLL_S = 1.0


def launcher_for(session: UiSession, kind: str) -> Callable[..., st.Job] | None:
    return session.app.studio.job_launchers.get(kind)


def not_available(session: UiSession, kind: str) -> str:
    offered = ", ".join(sorted(session.app.studio.job_launchers)) or "none"
    return (
        f"{kind} jobs are not available in this studio: no job launcher for {kind!r} is "
        f"registered (offered: {offered}); see studio.serve.JOB_LAUNCHERS"
    )


def log_tail(path: str | None, data_dir: Path, lines: int = LOG_LINES) -> str:
    """The last ``lines`` lines of a job's log (only files inside the data folder)."""
    if not path:
        return ""
    p = Path(path).resolve()
    if not p.is_relative_to(Path(data_dir).resolve()) or not p.is_file():
        return ""
    with p.open("rb") as f:
        f.seek(0, 2)
        f.seek(max(0, f.tell() - 8192))
        text = f.read().decode("utf-8", "replace")
    return "\n".join(text.splitlines()[-lines:])


class JobWatcher:
    def __init__(self, session: UiSession, kind: str, render: Callable[[st.Job], None]) -> None:
        self.session = session
        self.kind = kind
        self.render = render
        gui = session.gui
        self.job = gui.add_dropdown("Job", (NO_JOBS,), initial_value=NO_JOBS)
        self.refresh = gui.add_button("Refresh jobs")
        self.status = gui.add_markdown("")
        self.progress = gui.add_progress_bar(0.0)
        self.cancel = gui.add_button("Cancel job", color="red", disabled=True)
        self.log = gui.add_markdown("")
        self.cancel.on_click(lambda _: self._cancel())
        self.refresh.on_click(lambda _: self._refresh())
        self.job.on_update(lambda e: self._refresh(list_too=False) if e.client else None)
        self._last_poll = 0.0
        self._last: tuple | None = None
        self.refresh_list()

    def _refresh(self, list_too: bool = True) -> None:
        if list_too:
            self.refresh_list()
        self.poll(force=True)

    def refresh_list(self, select: int | None = None) -> None:
        page = st.list_jobs(self.session.store, kind=self.kind, limit=50)
        options = tuple(f"#{j.id} {j.status}" for j in page.items) or (NO_JOBS,)
        current = self.selected_id()
        self.job.options = options
        want = select if select is not None else current
        for o in options:
            if want is not None and o.startswith(f"#{want} "):
                self.job.value = o
                break

    def selected_id(self) -> int | None:
        v = str(self.job.value)
        if not v.startswith("#"):
            return None
        return int(v[1:].split()[0])

    def _cancel(self) -> None:
        job_id = self.selected_id()
        if job_id is None:
            return
        try:
            job = st.request_cancel(self.session.store, job_id=job_id)
        except st.StoreError as exc:
            self.session.error(exc, "Cancel failed")
            return
        self.session.notify("Cancel", f"job {job.id}: {job.status} (cancel requested)")
        self.poll(force=True)

    def poll(self, force: bool = False) -> None:
        now = time.monotonic()
        if not force and now - self._last_poll < POLL_S:
            return
        self._last_poll = now
        job_id = self.selected_id()
        if job_id is None:
            return
        try:
            job = st.get_job(self.session.store, job_id=job_id)
        except st.StoreError:
            return
        tail = log_tail(job.log_path, self.session.app.data_dir)
        key = (job.id, job.status, job.progress, job.message, job.ended_at, tail)
        if key == self._last and not force:
            return
        if self._last is not None and self._last[0] == job.id and self._last[1] != job.status:
            self.refresh_list(select=job.id)
        self._last = key
        self.status.content = f"**Job {job.id}** {job.kind}: **{job.status}** · {job.message}"
        self.progress.value = 100.0 * float(job.progress or 0.0)
        self.cancel.disabled = job.status not in ("queued", "running")
        # wrapped (a code block cuts long lines, e.g. after the logger's name)
        self.log.content = (
            "<pre style='white-space:pre-wrap;overflow-wrap:anywhere;font-size:11px'>"
            f"{html.escape(tail)}</pre>"
            if tail
            else ""
        )
        self.render(job)
