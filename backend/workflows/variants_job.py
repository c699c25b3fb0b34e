"""Dataset variants as a job: ``python -m backend.workflows.variants_job --job-id N``.

Re-replays every raw demo behind a dataset as another variant (DESIGN.md section 1,
workflow 4) and stores the successful replays as a new dataset: the job's shell around
:func:`backend.workflows.service.variants`. Config: the keys of
:class:`backend.workflows.requests.VariantsRequest` (``dataset``, ``variant``, ``out``,
``force_matching``, ``keep_failed``).

Each replay runs on the job's own twin and is stored like any other. Progress is the
fraction of raw demos replayed; cancelling stops after the replay in flight.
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
from backend.workflows.requests import VariantsRequest

log = logging.getLogger("backend.workflows.variants_job")


def _run(store: st.Store, data_dir: Path, job: Any, watch: CancelWatch) -> int:
    from backend.workflows.service import variants
    from sim.configs import ConfigError

    def report(k: int, total: int, succeeded: int) -> None:
        st.update_job(
            store,
            job_id=job.id,
            progress=k / total,
            message=f"replayed {k}/{total} ({succeeded} succeeded)",
        )

    try:
        request = VariantsRequest.from_config(job.config)
        out = variants(store, request, on_replay=report, should_stop=watch)
    except ConfigError as exc:
        st.update_job(store, job_id=job.id, status="failed", message=f"bad config: {exc}")
        return EXIT_CONFIG
    except Exception as exc:
        log.exception("variants job %d failed", job.id)
        st.update_job(store, job_id=job.id, status="failed", message=f"{type(exc).__name__}: {exc}")
        return EXIT_FAILED
    if out.cancelled:
        st.update_job(
            store,
            job_id=job.id,
            status="cancelled",
            message=f"cancelled after {out.replayed} of {out.replays} replays",
            result={"episodes": out.episodes},
        )
        return EXIT_CANCELLED
    st.update_job(
        store,
        job_id=job.id,
        status="succeeded",
        result={
            "episodes": out.episodes,
            "dataset": out.dataset,
            "replays": out.replays,
            "succeeded": out.succeeded,
        },
        message=f"{out.succeeded}/{out.replays} {request.variant} replays succeeded"
        + (f"; dataset {out.dataset!r} ({len(out.episodes)} replays)" if out.dataset else ""),
    )
    return EXIT_OK


def main(argv: Sequence[str] | None = None) -> int:
    return job_main(argv, "python -m backend.workflows.variants_job", _run, "replaying")


if __name__ == "__main__":
    raise SystemExit(main())
