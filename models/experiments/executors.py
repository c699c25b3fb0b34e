"""Run an experiment's cell jobs: a local pool of job processes, or Ray tasks.

Both take queued cell jobs (:mod:`models.experiments.cell_job`) and return when every one
has ended; each job reports its own status, progress and result in the store, so the
job system (``GET /jobs``, the browser) shows the grid whichever executor runs it, and a
cell that fails is one failed job while the rest go on.

- ``local``: at most ``workers`` job processes at a time through the job runner
  (:func:`backend.jobs.runner.start`), each with ``cores // workers`` threads.
- ``ray``: one Ray task per cell asking for ``cpus_per_cell`` CPUs and ``gpus_per_cell``
  GPUs, so the same spec spreads over a cluster. ``ray.init`` joins ``address`` (or
  ``$RAY_ADDRESS``) when given, else starts a local Ray with the usable cores, a small
  object store and no dashboard, and shuts it down after. On a cluster every node must
  see the data folder at the same path (a shared file system): the cells read the
  datasets and write their models and rollouts there.

Cancelling (``should_stop``) sets every unfinished cell's cancel flag; a running cell
stops at its next check (training step or test episode) and records ``cancelled``.
"""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Callable, Sequence
from pathlib import Path

from backend import store as st
from backend.jobs import runner
from backend.jobs.resources import usable_cores
from backend.store import jobs as store_jobs
from sim.render_env import apply_render_defaults

log = logging.getLogger(__name__)
EXECUTORS = ("local", "ray")
FINAL = ("succeeded", "failed", "cancelled")
POLL_S = 0.5


def default_workers() -> int:
    """Local workers by default: one per two usable cores, at least one."""
    return max(1, usable_cores() // 2)


def _cancel_unfinished(store: st.Store, job_ids: Sequence[int], *, signal: bool) -> None:
    """Set the cancel flag of every unfinished job (and SIGTERM a local job's process
    group when ``signal``; a Ray worker is left running and stops at its next check)."""
    for job_id in job_ids:
        job = store_jobs.get_job(store, job_id=job_id)
        if job.status in FINAL or job.cancel_requested:
            continue
        try:
            if signal:
                runner.cancel(store, job_id)
            else:
                store_jobs.request_cancel(store, job_id=job_id)
        except st.Conflict:  # it ended meanwhile
            pass


def run_local(
    store: st.Store,
    data_dir: Path,
    jobs: Sequence[st.Job],
    *,
    workers: int,
    should_stop: Callable[[], bool] = lambda: False,
    on_change: Callable[[], None] = lambda: None,
) -> None:
    """Run the queued cell ``jobs`` as job processes, ``workers`` at a time."""
    if workers < 1:
        raise ValueError(f"workers must be at least 1, got {workers}")
    threads = max(1, usable_cores() // workers)
    pending = list(jobs)
    running: dict[int, object] = {}
    try:
        while pending or running:
            if should_stop():
                _cancel_unfinished(store, [j.id for j in pending] + list(running), signal=True)
                pending.clear()
            while pending and len(running) < workers:
                job = pending.pop(0)
                running[job.id] = runner.start(store, job, data_dir=data_dir, threads=threads)
            for job_id, proc in list(running.items()):
                if proc.poll() is not None:  # type: ignore[attr-defined]
                    # the reaper marks a process that died without reporting; wait for it
                    deadline = time.monotonic() + 5
                    while time.monotonic() < deadline:
                        if store_jobs.get_job(store, job_id=job_id).status in FINAL:
                            break
                        time.sleep(0.05)
                    del running[job_id]
                    on_change()
            time.sleep(POLL_S)
    except BaseException:
        _cancel_unfinished(store, [j.id for j in pending] + list(running), signal=True)
        raise


def _ray_cell(data_dir: str, job_id: int, threads: int) -> int:
    """The Ray task: run one cell job in this worker process."""
    apply_render_defaults()
    from models.experiments.cell_job import run_cell

    return run_cell(data_dir, job_id, threads)


def run_ray(
    store: st.Store,
    data_dir: Path,
    jobs: Sequence[st.Job],
    *,
    cpus_per_cell: float,
    gpus_per_cell: float,
    address: str | None = None,
    should_stop: Callable[[], bool] = lambda: False,
    on_change: Callable[[], None] = lambda: None,
) -> dict[str, object]:
    """Run the queued cell ``jobs`` as Ray tasks; returns what Ray had (its resources)."""
    try:
        import ray
    except ImportError:  # pragma: no cover - a dependency
        raise RuntimeError("the ray executor needs ray: pip install 'ray[default]'") from None
    started = False
    if not ray.is_initialized():
        apply_render_defaults()  # the workers inherit it
        if address or os.environ.get("RAY_ADDRESS"):
            ray.init(address=address or None, log_to_driver=False)
        else:
            ray.init(
                num_cpus=usable_cores(),
                include_dashboard=False,
                object_store_memory=200_000_000,
                log_to_driver=False,
            )
            started = True
    resources = {k: v for k, v in ray.cluster_resources().items() if k in ("CPU", "GPU")}
    log.info("ray: %s (%s)", resources, "started here" if started else "joined")
    task = ray.remote(_ray_cell).options(
        num_cpus=cpus_per_cell, num_gpus=gpus_per_cell, max_retries=0
    )
    threads = max(1, int(cpus_per_cell))
    refs = {task.remote(str(data_dir), job.id, threads): job.id for job in jobs}
    try:
        while refs:
            if should_stop():
                _cancel_unfinished(store, list(refs.values()), signal=False)
            ready, _ = ray.wait(list(refs), num_returns=1, timeout=POLL_S)
            for ref in ready:
                job_id = refs.pop(ref)
                try:
                    ray.get(ref)
                except Exception as exc:  # the worker died or the task raised
                    job = store_jobs.get_job(store, job_id=job_id)
                    if job.status not in FINAL:
                        store_jobs.update_job(
                            store,
                            job_id=job_id,
                            status="failed",
                            message=f"ray task failed: {type(exc).__name__}: {exc}"[:2000],
                        )
                on_change()
    except BaseException:
        _cancel_unfinished(store, list(refs.values()), signal=False)
        for ref in refs:
            ray.cancel(ref, force=True)
        raise
    finally:
        if started:
            ray.shutdown()
    return resources
