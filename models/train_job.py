"""A training job: ``python -m models.train_job --job-id N [--data DIR]``.

Run by the backend's job runner as a subprocess in its own process group. It reads its frozen
config (see :mod:`models.request`) from the store's jobs table, marks the job running,
reports progress (fraction of steps), a message (step, loss, lr) and the loss curve (in
``result``) as it trains, registers the trained model, and ends the job ``succeeded``,
``failed`` (with the reason) or ``cancelled``.

Cancellation: SIGTERM or SIGINT, or the job's ``cancel_requested`` flag (polled every
``POLL_S``); the loop stops at the next step boundary (one step: < 0.1 s on ``cpu-small``,
~2.5 s for ``paper`` on a CPU), saves a resumable checkpoint and records ``cancelled``.

Exit codes: 0 succeeded, 1 failed, 2 bad config or unknown job, 3 cancelled.
"""

from __future__ import annotations

import argparse
import logging
import os
import signal
import sys
import time
from pathlib import Path
from typing import Any

from backend import store as st
from backend.datadir import default_data_dir
from backend.store import jobs as store_jobs
from models.errors import ModelsError, TrainingCancelled
from models.request import RequestError, TrainRequest
from models.run_training import train_from_store
from models.trainer import Progress

log = logging.getLogger("models.train_job")

EXIT_OK, EXIT_FAILED, EXIT_CONFIG, EXIT_CANCELLED = 0, 1, 2, 3
POLL_S = 0.5
JOB_KIND = "train"  # the kind the studio creates training jobs with (a suggestion)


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
    """Log ``models`` at INFO to the job's log file (the runner's, or ``<data>/jobs/job-N.log``).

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
    models_log = logging.getLogger("models")
    if models_log.getEffectiveLevel() > logging.INFO:
        models_log.setLevel(logging.INFO)
    models_log.addHandler(handler)
    return handler


def run_job(store: st.Store, data_dir: Path, job_id: int) -> int:
    """Run training job ``job_id`` to its end; return the exit code (see module docstring)."""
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
        store, job_id=job_id, status="running", pid=os.getpid(), message="loading dataset"
    )
    watch = CancelWatch(store, job_id)
    previous = {sig: signal.signal(sig, watch.on_signal) for sig in (signal.SIGTERM, signal.SIGINT)}
    try:
        return _train(store, data_dir, job, watch)
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)
        if handler is not None:
            logging.getLogger("models").removeHandler(handler)
            handler.close()


def _train(store: st.Store, data_dir: Path, job: Any, watch: CancelWatch) -> int:
    job_id = job.id
    try:
        request = TrainRequest.from_config(job.config)
    except (RequestError, ModelsError) as exc:
        store_jobs.update_job(store, job_id=job_id, status="failed", message=f"bad config: {exc}")
        log.error("job %d: bad config: %s", job_id, exc)
        return EXIT_CONFIG
    curve: list[list[float]] = []

    def report(p: Progress) -> None:
        curve.append([p.step, p.loss])
        store_jobs.update_job(
            store,
            job_id=job_id,
            progress=min(p.step / p.steps, 1.0),
            message=f"step {p.step}/{p.steps} loss {p.loss:.4g} lr {p.lr:.3g}",
            result={"loss_curve": curve, "samples_per_s": p.samples_per_s},
        )
        log.info(
            "step %d/%d loss %.5g lr %.3g (%.0f samples/s, loader %.1f%%)",
            p.step,
            p.steps,
            p.loss,
            p.lr,
            p.samples_per_s,
            100 * p.loader_share,
        )

    try:
        outcome = train_from_store(store, data_dir, request, job_id, report, watch)
    except TrainingCancelled as exc:
        why = f"signal {signal.Signals(watch.signalled).name}" if watch.signalled else "cancel flag"
        store_jobs.update_job(
            store,
            job_id=job_id,
            status="cancelled",
            message=f"{exc} ({why})",
            result={"loss_curve": curve},
        )
        log.warning("job %d cancelled: %s (%s)", job_id, exc, why)
        return EXIT_CANCELLED
    except ModelsError as exc:  # dataset, checkpoint, profile problems: the user can fix them
        store_jobs.update_job(
            store, job_id=job_id, status="failed", message=str(exc), result={"loss_curve": curve}
        )
        log.error("job %d failed: %s", job_id, exc)
        return EXIT_FAILED
    except Exception as exc:
        log.exception("job %d failed unexpectedly", job_id)
        store_jobs.update_job(
            store,
            job_id=job_id,
            status="failed",
            message=f"internal error: {type(exc).__name__}: {exc}",
        )
        return EXIT_FAILED
    r = outcome.result
    store_jobs.update_job(
        store,
        job_id=job_id,
        status="succeeded",
        message=f"model {outcome.model.id}: {r.step} steps, final loss {r.final_loss:.4g}",
        result={
            "model_id": outcome.model.id,
            "checkpoint": str(r.checkpoint),
            "final_loss": r.final_loss,
            "loss_curve": [list(p) for p in r.loss_curve],
            "samples_per_s": r.samples_per_s,
            "loader_share": r.loader_share,
            "weights_source": r.weights_source,
        },
    )
    return EXIT_OK


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m models.train_job", description=__doc__.split("\n")[0]
    )
    parser.add_argument("--job-id", type=int, required=True, help="id of a queued train job")
    parser.add_argument(
        "--data", type=Path, default=None, help="data folder (default: $STS_STUDIO_DATA)"
    )
    args = parser.parse_args(argv)
    logging.basicConfig(
        level=os.environ.get("STS_STUDIO_LOG", "INFO").upper(),
        format="%(asctime)s %(levelname)s %(name)s: %(message)s",
        stream=sys.stderr,
    )
    data_dir = args.data or default_data_dir()
    try:
        store = st.Store.open_in(data_dir)
    except st.StoreError as exc:
        log.error("cannot open the store in %s: %s", data_dir, exc)
        return EXIT_CONFIG
    try:
        return run_job(store, data_dir, args.job_id)
    finally:
        store.close()


if __name__ == "__main__":
    raise SystemExit(main())
