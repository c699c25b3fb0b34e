"""Dataset variants as a job: ``python -m backend.workflows.variants_job --job-id N``.

Re-replays every raw demo behind a dataset as another variant (DESIGN.md section 1,
workflow 4) and stores the successful replays as a new dataset. Config: the keys of
:class:`backend.workflows.requests.VariantsRequest`:

- ``dataset``: a dataset of raw demos, or of replays (their raw demos are used);
- ``variant``: ``no_fm`` (no force matching, labels copied from the earlier replay of the
  same raw demo, else its first contact), ``fm`` (force matching with the active
  calibration, labels copied likewise), ``tactile_only`` or ``visual_only`` (force
  matching if a calibration is active and ``force_matching`` is not false; the sensor
  stays in that mode);
- ``out`` (optional): the new dataset's name (default ``<dataset>-<variant>``).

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


def raw_ids_of(store: st.Store, dataset: str) -> list[int]:
    """The raw demos behind a dataset (its raw episodes, and the parents of its replays)."""
    ids = st.resolve_dataset(store, name=dataset)
    out: list[int] = []
    for i in ids:
        ep = st.get_episode(store, episode_id=i)
        rid = i if ep.kind == "raw" else ep.parent_id
        if rid is not None and rid not in out:
            out.append(rid)
    return out


def _run(store: st.Store, data_dir: Path, job: Any, watch: CancelWatch) -> int:
    from backend.workflows.headless import HeadlessRig
    from backend.workflows.service import copied_switch, replay_dataset
    from sim.configs import ConfigError

    try:
        request = VariantsRequest.from_config(job.config)
        raw_ids = raw_ids_of(store, request.dataset)
    except (ConfigError, st.NotFound) as exc:
        st.update_job(store, job_id=job.id, status="failed", message=f"bad config: {exc}")
        return EXIT_CONFIG
    dataset, variant = request.dataset, request.variant
    if not raw_ids:
        st.update_job(
            store,
            job_id=job.id,
            status="failed",
            message=f"bad config: dataset {dataset!r} has no usable raw demos",
        )
        return EXIT_CONFIG
    fm = variant == "fm" or (
        variant in ("tactile_only", "visual_only")
        and request.force_matching
        and st.active_calibration(store) is not None
    )
    rig = HeadlessRig(store=store)
    done: list[int] = []
    try:
        for k, rid in enumerate(raw_ids):
            if watch():
                st.update_job(
                    store,
                    job_id=job.id,
                    status="cancelled",
                    message=f"cancelled after {k} of {len(raw_ids)} replays",
                    result={"episodes": done},
                )
                return EXIT_CANCELLED
            if variant in ("no_fm", "fm"):
                try:
                    copied_switch(store, rid)
                    labels = "copy"
                except ConfigError:
                    labels = "first_contact"
            else:
                labels = "tactile" if variant == "tactile_only" else "visual"
            ((_, res),) = replay_dataset(rig, store, [rid], fm=fm, labels=labels)
            if res.outcome == "success":
                done.append(res.episode_id)
            st.update_job(
                store,
                job_id=job.id,
                progress=(k + 1) / len(raw_ids),
                message=f"replayed {k + 1}/{len(raw_ids)} ({len(done)} succeeded)",
            )
    except Exception as exc:
        log.exception("variants job %d failed", job.id)
        st.update_job(store, job_id=job.id, status="failed", message=f"{type(exc).__name__}: {exc}")
        return EXIT_FAILED
    finally:
        rig.close()
    name = request.out_name
    result: dict[str, Any] = {"episodes": done, "dataset": None, "replays": len(raw_ids)}
    if done:
        ds = st.create_dataset(
            store, name=name, episode_ids=done, description=f"{variant} variant of {dataset}"
        )
        result["dataset"] = ds.name
    st.update_job(
        store,
        job_id=job.id,
        status="succeeded",
        result=result,
        message=f"{len(done)}/{len(raw_ids)} {variant} replays succeeded"
        + (f"; dataset {name!r}" if done else ""),
    )
    return EXIT_OK


def main(argv: Sequence[str] | None = None) -> int:
    return job_main(argv, "python -m backend.workflows.variants_job", _run, "replaying")


if __name__ == "__main__":
    raise SystemExit(main())
