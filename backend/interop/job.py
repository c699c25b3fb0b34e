"""Export and import as jobs: ``python -m backend.interop.job --job-id N [--data DIR]``.

Kind ``export``: config of :class:`~backend.interop.requests.ExportRequest` (dataset,
format, name under ``<data>/exports``, codec, valid_fraction). Kind ``import``: config of
:class:`~backend.interop.requests.ImportRequest` (path inside the data folder, format,
dataset, quat_order, task). Progress is the fraction of episodes done; cancelling stops
before the next episode, and leaves nothing: no export folder, no imported dataset
(episodes already recorded are soft-deleted). The result names what was made, with its
size on disk and how long it took.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from backend import store as st
from backend.interop.errors import Cancelled
from backend.interop.requests import ExportRequest, ImportRequest, execute
from backend.jobs import harness

log = logging.getLogger("backend.interop.job")


KINDS: dict[str, type[ExportRequest] | type[ImportRequest]] = {
    "export": ExportRequest,
    "import": ImportRequest,
}


def _run(store: st.Store, data_dir: Path, job: Any, watch: harness.CancelWatch) -> int:
    kind = KINDS.get(job.kind)
    if kind is None:
        st.update_job(
            store,
            job_id=job.id,
            status="failed",
            message=f"bad config: job kind {job.kind!r}; this module runs {', '.join(KINDS)}",
        )
        return harness.EXIT_CONFIG

    def report(fraction: float, message: str) -> None:
        st.update_job(store, job_id=job.id, progress=min(max(fraction, 0.0), 1.0), message=message)

    try:
        req = kind.from_config(job.config)
        result = execute(req, store, req.location_in(data_dir), progress=report, cancelled=watch)
    except Cancelled as exc:
        st.update_job(store, job_id=job.id, status="cancelled", message=f"{exc}; nothing was kept")
        return harness.EXIT_CANCELLED
    except (st.InvalidValue, st.NotFound, st.Conflict) as exc:
        st.update_job(store, job_id=job.id, status="failed", message=f"bad config: {exc}")
        return harness.EXIT_CONFIG
    except Exception as exc:
        log.exception("%s job %d failed", job.kind, job.id)
        st.update_job(store, job_id=job.id, status="failed", message=f"{type(exc).__name__}: {exc}")
        return harness.EXIT_FAILED
    what = result.get("path") or f"dataset {result.get('dataset')!r}"
    message = f"{job.kind} done: {what}"
    st.update_job(
        store, job_id=job.id, status="succeeded", progress=1, result=result, message=message
    )
    return harness.EXIT_OK


def main(argv: Sequence[str] | None = None) -> int:
    return harness.job_main(argv, "python -m backend.interop.job", _run, "starting")


if __name__ == "__main__":
    raise SystemExit(main())
