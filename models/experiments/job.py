"""An experiment as a job: ``python -m models.experiments.job --job-id N [--data DIR]``.

Config (checked and expanded at submission by ``studio.job_checks``): ``spec`` (the
experiment spec's fields, :class:`models.experiments.spec.ExperimentSpec`), ``executor``
(``local`` or ``ray``), ``workers`` (local cells at a time, optional), ``address`` (a Ray
cluster, optional) and ``retry_failed``. What the Experiments tab's **Run** and
``POST /jobs`` with kind ``experiment`` start; the same run as ``sts-studio experiment
run``. Cancel the job to cancel its cells. Exit codes as in :mod:`backend.jobs.harness`.
"""

from __future__ import annotations

import logging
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
)
from backend.store import jobs as store_jobs

log = logging.getLogger("models.experiments.job")


def _experiment(store: st.Store, data_dir: Path, job: Any, watch: CancelWatch) -> int:
    from models.experiments.data import ExperimentCancelled
    from models.experiments.run import run_experiment
    from models.experiments.spec import ExperimentSpec
    from models.request import RequestError

    config = job.config or {}
    try:
        spec = ExperimentSpec.from_dict(config.get("spec"))  # type: ignore[arg-type]
        executor = config.get("executor", "local")
        workers = config.get("workers")
    except RequestError as exc:
        store_jobs.update_job(store, job_id=job.id, status="failed", message=f"bad config: {exc}")
        return EXIT_CONFIG
    try:
        run_experiment(
            store,
            data_dir,
            spec,
            executor=executor,
            workers=workers,
            address=config.get("address"),
            retry_failed=bool(config.get("retry_failed", False)),
            say=log.info,
            should_stop=watch,
            job_id=job.id,
        )
    except ExperimentCancelled:
        return EXIT_CANCELLED
    except Exception:
        log.exception("experiment %s failed", spec.name)
        return EXIT_FAILED  # run_experiment recorded the error on the job
    status = store_jobs.get_job(store, job_id=job.id).status
    return {"succeeded": EXIT_OK, "cancelled": EXIT_CANCELLED}.get(status, EXIT_FAILED)


def main(argv: Sequence[str] | None = None) -> int:
    return job_main(argv, "python -m models.experiments.job", _experiment, "preparing the data")


if __name__ == "__main__":
    raise SystemExit(main())
