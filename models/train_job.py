"""A training job: ``python -m models.train_job --job-id N [--data DIR]``.

Run by the backend's job runner as a subprocess in its own process group. It reads its frozen
config (see :mod:`models.request`) from the store's jobs table, marks the job running,
reports progress (fraction of steps), a message (step, loss, lr) and the loss curve (in
``result``) as it trains, registers the trained model, and ends the job ``succeeded``,
``failed`` (with the reason) or ``cancelled``.

Cancellation: SIGTERM or SIGINT, or the job's ``cancel_requested`` flag (polled every
``backend.jobs.harness.POLL_S``); the loop stops at the next phase of the step in flight (forward,
backward, update: well under a second on ``cpu-small``, a few seconds for ``paper`` on a CPU),
saves a resumable checkpoint and records ``cancelled``.

Exit codes: 0 succeeded, 1 failed, 2 bad config or unknown job, 3 cancelled.
"""

from __future__ import annotations

import logging
import signal
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from backend import store as st
from backend.jobs.harness import (
    EXIT_CANCELLED,
    EXIT_CONFIG,
    EXIT_FAILED,
    EXIT_OK,
    CancelWatch,
    job_main,
    run_store_job,
)
from backend.store import jobs as store_jobs
from models.devices import configure_threads
from models.errors import ModelsError, TrainingCancelled
from models.request import RequestError, TrainRequest
from models.run_training import train_from_store
from models.trainer import Progress

log = logging.getLogger("models.train_job")

JOB_KIND = "train"  # the kind the studio creates training jobs with (a suggestion)
__all__ = ["EXIT_CANCELLED", "EXIT_CONFIG", "EXIT_FAILED", "EXIT_OK", "run_job"]


def run_job(store: st.Store, data_dir: Path, job_id: int) -> int:
    """Run training job ``job_id`` to its end; return the exit code (see module docstring)."""
    return run_store_job(store, data_dir, job_id, _train, "loading dataset")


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


def main(argv: Sequence[str] | None = None) -> int:
    configure_threads()  # before torch's pools start: the counts the runner chose
    return job_main(argv, "python -m models.train_job", _train, "loading dataset")


if __name__ == "__main__":
    raise SystemExit(main())
