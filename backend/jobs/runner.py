"""The local job runner: one subprocess per job, in its own process group.

A job is a store row (kind, frozen config) and a module run as
``python -m <module> --job-id N --data DIR``; the module reads its config from the
store, reports progress there and honours cancellation (the store's flag, or SIGTERM).
The backend starts job modules by name and never imports them (``models`` depends on
the backend, not the other way round). A reaper thread per job waits for the process
and marks a job that died without reporting as failed, with its exit code.

An experiment's cells are jobs too: its local executor starts them here a few at a time
(:func:`start`), its Ray executor runs the same job function in Ray tasks
(:mod:`models.experiments.executors`).
"""

from __future__ import annotations

import contextlib
import logging
import os
import signal
import subprocess
import sys
import threading
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from backend import store as st
from backend.jobs.resources import job_environment, job_threads
from sim.render_env import apply_render_defaults

log = logging.getLogger(__name__)

#: job kind -> module run as ``python -m``
JOB_MODULES: dict[str, str] = {
    "train": "models.train_job",
    "evaluate": "models.eval_job",
    "variants": "backend.workflows.variants_job",
    "export": "backend.interop.job",
    "import": "backend.interop.job",
    "experiment": "models.experiments.job",
    "experiment-cell": "models.experiments.cell_job",
}

EXIT_MEANING = {0: "succeeded", 1: "failed", 2: "bad config or unknown job", 3: "cancelled"}


def data_dir_of(store: st.Store) -> Path:
    """The data folder a store lives in."""
    return Path(store.path).resolve().parent


def launch(
    store: st.Store, kind: str, config: Mapping[str, Any], *, data_dir: Path | None = None
) -> st.Job:
    """Create a queued job of ``kind`` with ``config`` and start its process.

    Raises store.InvalidValue naming the valid kinds for an unknown one."""
    if kind not in JOB_MODULES:
        raise st.InvalidValue(
            "kind", f"unknown job kind {kind!r}; valid kinds: {', '.join(sorted(JOB_MODULES))}"
        )
    job = st.create_job(store, kind=kind, config=dict(config))
    start(store, job, data_dir=data_dir)
    return st.get_job(store, job_id=job.id)


def start(
    store: st.Store, job: st.Job, *, data_dir: Path | None = None, threads: int | None = None
) -> subprocess.Popen:
    """Start the process of a queued job (``launch`` creates and starts; an experiment
    creates its cells' jobs first and starts them as workers free up). ``threads``: the
    job's thread count (default: the cores the studio leaves)."""
    data = data_dir or data_dir_of(store)
    logs = data / "jobs"
    logs.mkdir(parents=True, exist_ok=True)
    log_path = logs / f"job-{job.id}.log"
    # fewer threads than cores and a lower priority: the studio beside it keeps its tick
    env = job_environment(os.environ, threads=threads or job_threads())
    apply_render_defaults(env)
    env["STS_STUDIO_JOB_STDERR_IS_LOG"] = "1"  # its stderr already goes to the log file
    with open(log_path, "ab") as out:
        proc = subprocess.Popen(
            [
                sys.executable,
                "-m",
                JOB_MODULES[job.kind],
                "--job-id",
                str(job.id),
                "--data",
                str(data),
            ],
            stdout=out,
            stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL,
            start_new_session=True,  # its own process group: cancel stops it and its children
            env=env,
        )
    st.update_job(store, job_id=job.id, pid=proc.pid, log_path=str(log_path))
    threading.Thread(
        target=_reap, args=(store, job.id, proc), name=f"job-{job.id}-reaper", daemon=True
    ).start()
    log.info("job %d (%s) started as pid %d, log %s", job.id, job.kind, proc.pid, log_path)
    return proc


def _reap(store: st.Store, job_id: int, proc: subprocess.Popen) -> None:
    code = proc.wait()
    try:
        job = st.get_job(store, job_id=job_id)
        if job.status in ("queued", "running"):
            status = "cancelled" if code == 3 else "failed"
            st.update_job(
                store,
                job_id=job_id,
                status=status,
                message=f"job process exited with code {code} ({EXIT_MEANING.get(code, 'crashed')}) without reporting; see {job.log_path}",
            )
    except st.StoreError as exc:  # the store may be closed at shutdown
        log.debug("could not reap job %d: %s", job_id, exc)


def cancel(store: st.Store, job_id: int) -> st.Job:
    """Ask a job to stop: the store's flag, then SIGTERM to its process group."""
    job = st.request_cancel(store, job_id=job_id)
    if job.status == "running" and job.pid:
        with contextlib.suppress(ProcessLookupError, PermissionError):  # it already ended
            os.killpg(job.pid, signal.SIGTERM)
    return st.get_job(store, job_id=job_id)
