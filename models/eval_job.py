"""An evaluation job: ``python -m models.eval_job --job-id N [--data DIR]``.

Config (the job's frozen JSON object): the keys of :class:`models.request.EvalRequest`
(``model_id``, ``task``, ``episodes``, ``test_seed``, ``max_steps``, ``physics_seed``).
Every rollout runs through a headless twin rig (:func:`models.evaluate.evaluate`) and is
stored as a ``rollout`` episode with the model as its policy; progress is episodes done /
episodes, the message says the last verdict, and ``result`` holds the success rate, the
failures of the policy and of the twin counted apart (``policy_failures``,
``twin_failures``: a rollout the twin failed is aborted with the error and the job goes
on) and one row per rollout. Cancellation (SIGTERM/SIGINT or the cancel flag) aborts the
rollout in progress (kept for review) and records ``cancelled``.
Exit codes as in :mod:`backend.jobs.harness`.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import asdict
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
from backend.store import models as store_models
from models.devices import configure_threads
from models.errors import EvaluationCancelled, ModelsError
from models.evaluate import RolloutResult, evaluate
from models.policy import Policy
from models.request import EvalRequest, RequestError

log = logging.getLogger("models.eval_job")
JOB_KIND = "evaluate"  # the kind the studio creates evaluation jobs with (a suggestion)


def run_job(store: st.Store, data_dir: Path, job_id: int) -> int:
    """Run evaluation job ``job_id`` to its end; return the exit code."""
    return run_store_job(store, data_dir, job_id, _evaluate, "loading policy")


def _evaluate(store: st.Store, data_dir: Path, job: Any, watch: CancelWatch) -> int:
    job_id = job.id
    try:
        request = EvalRequest.from_config(job.config)
        model = store_models.get_model(store, model_id=request.model_id)
        policy = Policy.from_checkpoint(Path(model.checkpoint_path))
    except (RequestError, st.NotFound, ModelsError) as exc:
        store_jobs.update_job(store, job_id=job_id, status="failed", message=f"bad config: {exc}")
        log.error("job %d: %s", job_id, exc)
        return EXIT_CONFIG
    rows: list[dict[str, Any]] = []

    def summary() -> dict[str, Any]:
        wins = sum(r["success"] for r in rows)
        twin = sum(r["twin_failure"] for r in rows)
        return {
            "model_id": model.id,
            "task": request.task,
            "rollouts": rows,
            "success_rate": wins / len(rows) if rows else 0.0,
            "policy_failures": len(rows) - wins - twin,
            "twin_failures": twin,
        }

    def report(r: RolloutResult) -> None:
        rows.append(asdict(r))
        verdict = "success" if r.success else f"{_failure(r)} ({r.reason})"
        store_jobs.update_job(
            store,
            job_id=job_id,
            progress=len(rows) / request.episodes,
            message=f"episode {len(rows)}/{request.episodes}: {verdict}",
            result=summary(),
        )

    seeds = [request.test_seed + i for i in range(request.episodes)]
    try:
        evaluate(
            policy,
            request.task,
            seeds,
            store,
            model.id,
            request.max_steps,
            on_rollout=report,
            should_stop=watch,
            physics_seed=request.physics_seed,
        )
    except EvaluationCancelled as exc:
        store_jobs.update_job(
            store, job_id=job_id, status="cancelled", message=str(exc), result=summary()
        )
        return EXIT_CANCELLED
    except Exception as exc:
        log.exception("job %d failed", job_id)
        store_jobs.update_job(
            store,
            job_id=job_id,
            status="failed",
            message=f"{type(exc).__name__}: {exc}",
            result=summary(),
        )
        return EXIT_FAILED
    s = summary()
    twin = f", {s['twin_failures']} failed in the twin" if s["twin_failures"] else ""
    store_jobs.update_job(
        store,
        job_id=job_id,
        status="succeeded",
        result=s,
        message=f"{request.task}: {s['success_rate']:.0%} success over {len(rows)} episodes{twin}",
    )
    return EXIT_OK


def _failure(r: RolloutResult) -> str:
    return "twin failure" if r.twin_failure else "failure"


def main(argv: Sequence[str] | None = None) -> int:
    configure_threads()  # before torch's pools start: the counts the runner chose
    return job_main(argv, "python -m models.eval_job", _evaluate, "loading policy")


if __name__ == "__main__":
    raise SystemExit(main())
