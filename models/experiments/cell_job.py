"""One experiment cell as a job: train, then evaluate. ``python -m models.experiments.cell_job
--job-id N [--data DIR]``.

Config (the job's frozen JSON object, made by :mod:`models.experiments.run`):
``experiment`` (name), ``key`` (the cell's identity, :meth:`ExperimentSpec.cell_key`),
``cell`` (its axes), ``train`` (a :class:`models.request.TrainRequest` config: dataset,
observations, profile, seed, max_episodes, steps, device) and ``eval`` (task, episodes,
test_seed, max_steps). Progress: training to 0.8, then one step per test episode.
``result``: ``model_id``, ``success_rate``, ``episodes``, ``policy_failures``,
``twin_failures``, ``rollouts`` (one row per test episode: seed, success, reason, steps,
episode_id), ``final_loss``, ``train_s``, ``eval_s``, ``wall_s`` and the cell's settings.
The same function runs in a Ray task (:func:`run_cell`). Exit codes as in
:mod:`backend.jobs.harness`.
"""

from __future__ import annotations

import logging
import time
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

log = logging.getLogger("models.experiments.cell_job")
JOB_KIND = "experiment-cell"
TRAIN_SHARE = 0.8


def run_job(store: st.Store, data_dir: Path, job_id: int) -> int:
    """Run cell job ``job_id`` in this process; return the exit code."""
    return run_store_job(store, data_dir, job_id, _cell, "training")


def run_cell(data_dir: str, job_id: int, threads: int | None = None) -> int:
    """Open the store in ``data_dir`` and run cell job ``job_id`` (a Ray task's body)."""
    from models.devices import configure_threads

    configure_threads(threads)
    with st.Store.open_in(Path(data_dir), recover=False) as store:
        return run_job(store, Path(data_dir), job_id)


def _cell(store: st.Store, data_dir: Path, job: Any, watch: CancelWatch) -> int:
    from models.errors import EvaluationCancelled, ModelsError, TrainingCancelled
    from models.evaluate import RolloutResult, evaluate
    from models.policy import Policy
    from models.request import RequestError, TrainRequest
    from models.run_training import train_from_store

    job_id = job.id
    t0 = time.perf_counter()
    config = job.config
    try:
        request = TrainRequest.from_config(config["train"])
        ev = config["eval"]
        task, episodes, test_seed = ev["task"], int(ev["episodes"]), int(ev["test_seed"])
        max_steps = ev.get("max_steps")
    except (RequestError, ModelsError, KeyError, TypeError, ValueError) as exc:
        store_jobs.update_job(store, job_id=job_id, status="failed", message=f"bad config: {exc}")
        return EXIT_CONFIG
    result: dict[str, Any] = {"cell": config.get("cell"), "key": config.get("key")}

    def fail(status: str, message: str, code: int) -> int:
        result["wall_s"] = round(time.perf_counter() - t0, 2)
        store_jobs.update_job(store, job_id=job_id, status=status, message=message, result=result)
        return code

    def train_progress(p) -> None:
        store_jobs.update_job(
            store,
            job_id=job_id,
            progress=TRAIN_SHARE * min(p.step / p.steps, 1.0),
            message=f"training: step {p.step}/{p.steps} loss {p.loss:.4g}",
        )

    try:
        outcome = train_from_store(store, data_dir, request, job_id, train_progress, watch)
    except TrainingCancelled as exc:
        return fail("cancelled", f"cancelled while training: {exc}", EXIT_CANCELLED)
    except ModelsError as exc:
        log.error("cell %s: training failed: %s", config.get("key"), exc)
        return fail("failed", f"training failed: {exc}", EXIT_FAILED)
    except Exception as exc:
        log.exception("cell %s: training failed", config.get("key"))
        return fail("failed", f"training failed: {type(exc).__name__}: {exc}", EXIT_FAILED)
    model = outcome.model
    train_s = time.perf_counter() - t0
    result.update(
        model_id=model.id,
        final_loss=outcome.result.final_loss,
        train_s=round(train_s, 2),
        samples_per_s=outcome.result.samples_per_s,
    )
    rows: list[dict[str, Any]] = []

    def on_rollout(r: RolloutResult) -> None:
        rows.append(asdict(r))
        store_jobs.update_job(
            store,
            job_id=job_id,
            progress=TRAIN_SHARE + (1 - TRAIN_SHARE) * len(rows) / episodes,
            message=f"evaluating: episode {len(rows)}/{episodes}",
            result={**result, "rollouts": rows},
        )

    t1 = time.perf_counter()
    try:
        policy = Policy.from_checkpoint(Path(model.checkpoint_path))
        summary = evaluate(
            policy,
            task,
            [test_seed + i for i in range(episodes)],
            store,
            model.id,
            max_steps,
            on_rollout=on_rollout,
            should_stop=watch,
        )
    except EvaluationCancelled as exc:
        result["rollouts"] = rows
        return fail("cancelled", f"cancelled while evaluating: {exc}", EXIT_CANCELLED)
    except Exception as exc:
        log.exception("cell %s: evaluation failed", config.get("key"))
        result["rollouts"] = rows
        return fail("failed", f"evaluation failed: {type(exc).__name__}: {exc}", EXIT_FAILED)
    result.update(
        rollouts=rows,
        success_rate=summary.success_rate,
        episodes=len(rows),
        policy_failures=summary.policy_failures,
        twin_failures=summary.twin_failures,
        eval_s=round(time.perf_counter() - t1, 2),
        wall_s=round(time.perf_counter() - t0, 2),
    )
    store_jobs.update_job(
        store,
        job_id=job_id,
        status="succeeded",
        progress=1.0,
        message=f"model {model.id}: {summary.success_rate:.0%} success over {len(rows)} episodes",
        result=result,
    )
    return EXIT_OK


def main(argv: Sequence[str] | None = None) -> int:
    from models.devices import configure_threads

    configure_threads()  # before torch's pools start: the counts the runner chose
    return job_main(argv, "python -m models.experiments.cell_job", _cell, "training")


if __name__ == "__main__":
    raise SystemExit(main())
