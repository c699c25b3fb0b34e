"""What every job process shares: start-up checks, logging, cancellation, exit codes.

A job is ``python -m <module> --job-id N [--data DIR]`` (``models.train_job``,
``models.eval_job``, ``backend.workflows.variants_job``), started by the backend's job
runner in its own process group. :func:`run_store_job` checks the job can start (queued,
or marked running by the runner), logs to the job's log file, marks it running with our
pid, turns SIGTERM/SIGINT into a cancel request and hands over to the job's work
function, which reports through the store and returns an exit code.

Exit codes: 0 succeeded, 1 failed, 2 bad config or unknown job, 3 cancelled.
"""

from __future__ import annotations

import argparse
import logging
import os
import signal
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from backend import store as st
from backend.datadir import default_data_dir
from backend.jobs.resources import apply_in_job
from backend.store import jobs as store_jobs

log = logging.getLogger("backend.jobs")

EXIT_OK, EXIT_FAILED, EXIT_CONFIG, EXIT_CANCELLED = 0, 1, 2, 3
POLL_S = 0.5

Work = Callable[[st.Store, Path, Any, "CancelWatch"], int]


class CancelWatch:
    """True once a signal arrived or the store's cancel flag is set (polled at most every POLL_S)."""

    def __init__(self, store: st.Store, job_id: int) -> None:
        self.store = store
        self.job_id = job_id
        self.signalled: int | None = None
        self._last_poll = 0.0
        self._flag = False

    def on_signal(self, signum: int, _frame: Any) -> None:
        self.signalled = signum

    def __call__(self) -> bool:
        if self.signalled is not None or self._flag:
            return True
        now = time.monotonic()
        if now - self._last_poll >= POLL_S:
            self._last_poll = now
            self._flag = store_jobs.get_job(self.store, job_id=self.job_id).cancel_requested
        return self._flag


def _log_to_file(data_dir: Path, job: Any, store: st.Store) -> logging.Handler | None:
    """Log (the root logger) at INFO to the job's log file (the runner's, or ``<data>/jobs/job-N.log``).

    Returns the handler to remove afterwards (None when the runner already captures stderr
    into that file: ``$STS_STUDIO_JOB_STDERR_IS_LOG``).
    """
    path = Path(job.log_path) if job.log_path else data_dir / "jobs" / f"job-{job.id}.log"
    path.parent.mkdir(parents=True, exist_ok=True)
    if not job.log_path:
        store_jobs.update_job(store, job_id=job.id, log_path=str(path))
    if os.environ.get("STS_STUDIO_JOB_STDERR_IS_LOG"):
        return None
    handler = logging.FileHandler(path)
    handler.setLevel(logging.INFO)
    handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(name)s: %(message)s"))
    root = logging.getLogger()
    if root.getEffectiveLevel() > logging.INFO:
        root.setLevel(logging.INFO)
    root.addHandler(handler)
    return handler


def run_store_job(
    store: st.Store, data_dir: Path, job_id: int, work: Work, first_message: str = "starting"
) -> int:
    """Run job ``job_id`` with ``work(store, data_dir, job, watch)``; return its exit code."""
    try:
        job = store_jobs.get_job(store, job_id=job_id)
    except st.NotFound:
        log.error("no job %d in %s", job_id, store.path)
        return EXIT_CONFIG
    if job.status == "cancelled":
        log.warning("job %d was cancelled before it started", job_id)
        return EXIT_CANCELLED
    if job.status not in ("queued", "running"):  # the runner may mark it running first
        log.error("job %d is already %s; only a queued job can be started", job_id, job.status)
        return EXIT_CONFIG
    handler = _log_to_file(data_dir, job, store)
    store_jobs.update_job(
        store, job_id=job_id, status="running", pid=os.getpid(), message=first_message
    )
    watch = CancelWatch(store, job_id)
    previous = {sig: signal.signal(sig, watch.on_signal) for sig in (signal.SIGTERM, signal.SIGINT)}
    try:
        return work(store, data_dir, job, watch)
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)
        if handler is not None:
            logging.getLogger().removeHandler(handler)
            handler.close()


def job_main(argv: Sequence[str] | None, prog: str, work: Work, first_message: str) -> int:
    """Command-line entry of a job module: parse ``--job-id``/``--data``, open the store, run."""
    parser = argparse.ArgumentParser(prog=prog)
    parser.add_argument("--job-id", type=int, required=True, help="id of a queued job")
    parser.add_argument(
        "--data", type=Path, default=None, help="data folder (default: $STS_STUDIO_DATA)"
    )
    args = parser.parse_args(argv)
    logging.basicConfig(
        level=os.environ.get("STS_STUDIO_LOG", "INFO").upper(),
        format="%(asctime)s %(levelname)s %(name)s: %(message)s",
        stream=sys.stderr,
    )
    applied = apply_in_job()
    log.info("job threads %s, nice %d", applied["threads"] or "default", applied["nice"])
    data_dir = args.data or default_data_dir()
    try:
        store = st.Store.open_in(data_dir)
    except st.StoreError as exc:
        log.error("cannot open the store in %s: %s", data_dir, exc)
        return EXIT_CONFIG
    try:
        return run_store_job(store, data_dir, args.job_id, work, first_message)
    finally:
        store.close()
