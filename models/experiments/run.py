"""An experiment from spec to report: data once, cells as jobs, resumable.

:func:`run_experiment` records the run as a job of kind ``experiment`` (its config the
spec, its progress the finished cells, its result the report's summary; cancelling it
cancels the cells), makes or finds the shared data (:mod:`models.experiments.data`),
then makes one ``experiment-cell`` job per cell that has no finished result yet and
hands them to an executor (:mod:`models.experiments.executors`). A rerun of the same
spec skips every cell that succeeded, and every one that failed unless
``retry_failed``; a cell left queued or running by a run that died is run again.
"""

from __future__ import annotations

import contextlib
import logging
import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from backend import store as st
from backend.store import jobs as store_jobs
from backend.store.procs import is_running
from models.experiments import executors
from models.experiments.cell_job import JOB_KIND as CELL_KIND
from models.experiments.data import ExperimentCancelled, dataset_name, prepare
from models.experiments.report import build_report
from models.experiments.spec import ExperimentSpec

log = logging.getLogger(__name__)
EXPERIMENT_KIND = "experiment"
FINAL = ("succeeded", "failed", "cancelled")


def _all_jobs(store: st.Store, kind: str) -> list[st.Job]:
    out: list[st.Job] = []
    offset = 0
    while True:
        page = store_jobs.list_jobs(store, kind=kind, limit=500, offset=offset)
        out.extend(page.items)
        offset += len(page.items)
        if not page.items or offset >= page.total:
            return out


def cell_jobs(store: st.Store, name: str) -> dict[str, st.Job]:
    """The newest cell job per cell key of experiment ``name``."""
    out: dict[str, st.Job] = {}
    for job in _all_jobs(store, CELL_KIND):  # newest first
        if (job.config or {}).get("experiment") == name:
            out.setdefault(str(job.config.get("key")), job)
    return out


def experiment_jobs(store: st.Store, name: str | None = None) -> list[st.Job]:
    """The runs of experiment ``name`` (all experiments' when None), newest first."""
    return [
        j
        for j in _all_jobs(store, EXPERIMENT_KIND)
        if name is None or (j.config or {}).get("spec", {}).get("name") == name
    ]


def latest_spec(store: st.Store, name: str) -> ExperimentSpec:
    """The spec of the newest run of ``name``; RequestError listing the known names."""
    from models.request import RequestError

    runs = experiment_jobs(store, name)
    if not runs:
        known = sorted(
            {(j.config or {}).get("spec", {}).get("name") for j in experiment_jobs(store)}
        )
        raise RequestError(
            problems=[
                (
                    "name",
                    f"no experiment {name!r} in {store.path}; known experiments: "
                    f"{', '.join(k for k in known if k) or 'none yet'}",
                )
            ]
        )
    return ExperimentSpec.from_dict(runs[0].config["spec"])


def twin_optics() -> str:
    """The STS optics preset the twins of this process (and its jobs) use."""
    from sim.sts.config import default_sts_optics

    return default_sts_optics()


def check_same_twin(store: st.Store, name: str, job_id: int | None = None) -> str:
    """The optics preset of this run; RequestError when an earlier run of experiment
    ``name`` used another one (its data and cells would be reused as if the twin were
    the same)."""
    from models.request import RequestError
    from sim.sts.config import recorded_sts_optics

    optics = twin_optics()
    for run in experiment_jobs(store, name):
        if run.id == job_id:
            continue
        # runs recorded before the optics presets existed used today's "narrow" ones
        used = recorded_sts_optics((run.config or {}).get("sts_optics", "narrow"))
        if used != optics:
            raise RequestError(
                problems=[
                    (
                        "sts_optics",
                        f"experiment {name!r} was run with the {used!r} STS optics and this "
                        f"run would use {optics!r}; its data and cells are for the other "
                        "twin: give the run another name (--name)",
                    )
                ]
            )
    return optics


def _cell_config(spec: ExperimentSpec, cell, key: str) -> dict[str, Any]:
    return {
        "experiment": spec.name,
        "key": key,
        "cell": cell.to_dict(),
        "train": {
            "dataset": dataset_name(spec, cell.task, cell.variant, cell.mode),
            "observations": [cell.observations],
            "profile": spec.profile,
            "seed": cell.seed,
            "max_episodes": cell.demos,
            "steps": spec.steps,
            "device": spec.device,
        },
        "eval": {
            "task": cell.task,
            "episodes": spec.episodes,
            "test_seed": spec.test_seed,
            "max_steps": spec.max_steps,
        },
        "settings": spec.settings(),
    }


def plan(store: st.Store, spec: ExperimentSpec, *, retry_failed: bool = False) -> dict[str, Any]:
    """Which cells a run would start: ``{"run": [keys], "done": [...], "failed": [...],
    "running": [...]}`` (running: another live process has it)."""
    jobs = cell_jobs(store, spec.name)
    out: dict[str, list[str]] = {"run": [], "done": [], "failed": [], "running": []}
    for cell in spec.cells():
        key = spec.cell_key(cell)
        job = jobs.get(key)
        if job is None:
            out["run"].append(key)
        elif job.status == "succeeded":
            out["done"].append(key)
        elif job.status in ("failed", "cancelled"):
            out["run" if retry_failed else "failed"].append(key)
        elif is_running(job.pid) and job.status == "running":
            out["running"].append(key)
        else:  # queued or running, left by a run that died
            out["run"].append(key)
    return out


def run_experiment(
    store: st.Store,
    data_dir: Path,
    spec: ExperimentSpec,
    *,
    executor: str = "local",
    workers: int | None = None,
    address: str | None = None,
    retry_failed: bool = False,
    say: Callable[[str], None] = print,
    should_stop: Callable[[], bool] | None = None,
    job_id: int | None = None,
) -> dict[str, Any]:
    """Run ``spec`` to its report (see the module docstring); returns the report with
    ``job_id`` (the experiment's job), ``ran``, ``skipped`` and ``wall_s``. ``job_id``:
    the experiment job this run is (an ``experiment`` job process), else one is made."""
    from backend.jobs.harness import CancelWatch

    if executor not in executors.EXECUTORS:
        raise ValueError(
            f"unknown executor {executor!r}; valid executors: {', '.join(executors.EXECUTORS)}"
        )
    t0 = time.perf_counter()
    workers = workers or executors.default_workers()
    optics = check_same_twin(store, spec.name, job_id)
    if job_id is None:
        exp = store_jobs.create_job(
            store,
            kind=EXPERIMENT_KIND,
            config={
                "spec": spec.to_dict(),
                "executor": executor,
                "workers": workers,
                "sts_optics": optics,
            },
        )
    else:
        exp = store_jobs.get_job(store, job_id=job_id)
    store_jobs.update_job(
        store, job_id=exp.id, status="running", pid=os.getpid(), message="preparing the data"
    )
    watch = CancelWatch(store, exp.id)

    def stop() -> bool:
        return watch() or (should_stop is not None and should_stop())

    total = len(spec.cells())

    def progress() -> None:
        jobs = cell_jobs(store, spec.name)
        done = sum(j.status in FINAL for k, j in jobs.items() if k in keys_now)
        with contextlib.suppress(st.StoreError):
            store_jobs.update_job(
                store,
                job_id=exp.id,
                progress=done / max(len(keys_now), 1),
                message=f"cells: {done}/{len(keys_now)} of this run ended ({total} in the grid)",
            )

    keys_now: list[str] = []
    try:
        data = prepare(store, spec, say=say, should_stop=stop)
        todo = plan(store, spec, retry_failed=retry_failed)
        say(
            f"{spec.name}: {total} cells: {len(todo['run'])} to run, {len(todo['done'])} done, "
            f"{len(todo['failed'])} failed earlier (--retry-failed runs them), "
            f"{len(todo['running'])} running elsewhere"
        )
        by_key = {spec.cell_key(c): c for c in spec.cells()}
        keys_now = todo["run"]
        jobs = [
            store_jobs.create_job(store, kind=CELL_KIND, config=_cell_config(spec, by_key[k], k))
            for k in keys_now
        ]
        progress()
        if jobs:
            if executor == "local":
                say(f"running {len(jobs)} cells locally, {workers} at a time")
                executors.run_local(
                    store, data_dir, jobs, workers=workers, should_stop=stop, on_change=progress
                )
            else:
                say(
                    f"running {len(jobs)} cells on Ray ({address or os.environ.get('RAY_ADDRESS') or 'local'})"
                )
                resources = executors.run_ray(
                    store,
                    data_dir,
                    jobs,
                    cpus_per_cell=spec.cpus_per_cell,
                    gpus_per_cell=spec.gpus_per_cell,
                    address=address,
                    should_stop=stop,
                    on_change=progress,
                )
                say(f"ray had {resources}")
        report = build_report(store, spec, cell_jobs(store, spec.name), data_dir=data_dir)
    except ExperimentCancelled as exc:
        store_jobs.update_job(store, job_id=exp.id, status="cancelled", message=str(exc))
        raise
    except BaseException as exc:
        status = "cancelled" if isinstance(exc, KeyboardInterrupt) else "failed"
        with contextlib.suppress(st.StoreError):
            store_jobs.update_job(
                store,
                job_id=exp.id,
                status=status,
                message=f"{type(exc).__name__}: {exc}"[:2000],
            )
        raise
    cancelled = stop()
    report.update(
        job_id=exp.id,
        data=data,
        ran=len(keys_now),
        skipped=total - len(keys_now),
        wall_s=round(time.perf_counter() - t0, 1),
    )
    summary = {
        k: report[k]
        for k in (
            "experiment",
            "total",
            "succeeded",
            "failed",
            "effects",
            "figures",
            "ran",
            "skipped",
            "wall_s",
        )
    }
    summary["groups"] = report["groups"]
    store_jobs.update_job(
        store,
        job_id=exp.id,
        status="cancelled" if cancelled else "succeeded",
        progress=1.0,
        message=(
            f"{report['succeeded']}/{total} cells succeeded, {report['failed']} failed"
            + (" (cancelled)" if cancelled else "")
        ),
        result=summary,
    )
    return report
