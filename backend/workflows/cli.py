"""Headless command-line workflows on the twin: collect, calibrate, replay, variants
(DESIGN.md §6).

A thin shell: each command's config is the workflow's request
(:mod:`backend.workflows.requests`) plus ``--data`` and ``--json``; the work is done by
:mod:`backend.workflows.service`, and this module prints a readable summary (and, with
``--json``, one JSON object as the last line). Other modules import the service, never
this module.
"""

from __future__ import annotations

import json
import logging
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from backend.workflows.requests import (
    CalibrateRequest,
    CollectRequest,
    ReplayDatasetRequest,
    VariantsRequest,
    request_of,
)
from sim.configs import ConfigError

log = logging.getLogger(__name__)


#: metadata of the shell's own options: ``--data DIR`` and ``--json``
DATA = {"help": "data folder (default: $STS_STUDIO_DATA or ~/.local/share/sts-studio)"}
JSON = {"help": "print one JSON object as the last line"}


def open_store(data: Path | None) -> Any:
    from backend import store as st
    from backend.datadir import default_data_dir

    path = Path(data) if data is not None else default_data_dir()
    path.mkdir(parents=True, exist_ok=True)
    return st.Store.open_in(path)


@dataclass(frozen=True, kw_only=True)
class CollectConfig(CollectRequest):
    data: Path | None = field(default=None, metadata=DATA)
    json: bool = field(default=False, metadata=JSON)


def run_collect(cfg: CollectConfig) -> int:
    from backend.workflows.service import collect, twin_failures

    request = request_of(CollectRequest, cfg)
    with open_store(cfg.data) as store:
        done = collect(store, request)
    if done.dataset is None:
        print(f"no usable demos of {request.task}; nothing stored as a dataset")
        return 1
    failed = twin_failures(done.results)
    print(
        f"{request.task}: {done.success}/{len(done.results)} scripted demos succeeded; "
        f"dataset {done.dataset!r} holds {len(done.episodes)} episodes"
        + (f"; {failed} failed in the twin (aborted, kept for review)" if failed else "")
    )
    if cfg.json:
        print(
            json.dumps(
                {
                    "dataset": done.dataset,
                    "episodes": done.episodes,
                    "success": done.success,
                    "demos": len(done.results),
                    "twin_failures": failed,
                }
            )
        )
    return 0


@dataclass(frozen=True, kw_only=True)
class CalibrateConfig(CalibrateRequest):
    data: Path | None = field(default=None, metadata=DATA)
    json: bool = field(default=False, metadata=JSON)


def run_calibrate(cfg: CalibrateConfig) -> int:
    from backend.workflows.calibration_fit import CalibrationRefused
    from backend.workflows.headless import EpisodeFailed
    from backend.workflows.service import calibrate

    request = request_of(CalibrateRequest, cfg)
    with open_store(cfg.data) as store:
        try:
            run, cal_id = calibrate(store, request)
        except CalibrationRefused as exc:
            print(f"calibration refused: {exc}")
            return 2
        except EpisodeFailed as exc:
            print(f"calibration aborted, nothing stored as a calibration: {exc.reason}")
            return 1
    report = run.report()
    for axis, r in report.items():
        print(
            f"{axis:>3}: R2 {r['r2']:.4f}  {r['kind']:9s} slope {r['slope']:.4g}  "
            f"e in [{r['e_range'][0]:.4f}, {r['e_range'][1]:.4f}]  n={r['n']}"
        )
    print(f"calibration {cal_id} stored{' and active' if request.accept else ''}")
    if cfg.json:
        print(json.dumps({"calibration_id": cal_id, "active": request.accept, "fits": report}))
    return 0


@dataclass(frozen=True, kw_only=True)
class ReplayConfig(ReplayDatasetRequest):
    data: Path | None = field(default=None, metadata=DATA)
    json: bool = field(default=False, metadata=JSON)


def run_replay(cfg: ReplayConfig) -> int:
    from backend import store as st
    from backend.workflows.service import replay, twin_failures

    request = request_of(ReplayDatasetRequest, cfg)
    with open_store(cfg.data) as store:
        try:
            done = replay(store, request)
        except st.NoActiveCalibration as exc:
            raise ConfigError(f"{exc} (--no-fm)") from None
    results = [r for _, r in done.results]
    ok = len(done.episodes)
    failed = twin_failures(results)
    how = "force matching" if request.force_matching else "no force matching"
    print(
        f"{ok}/{len(results)} replays succeeded ({how}, labels {request.labels})"
        + (f"; {failed} failed in the twin (aborted, kept for review)" if failed else "")
    )
    if done.dataset is not None:
        print(f"dataset {done.dataset!r} holds {len(done.kept)} replays")
    if cfg.json:
        print(
            json.dumps(
                {
                    "dataset": done.dataset,
                    "success": ok,
                    "replays": len(results),
                    "twin_failures": failed,
                    "episodes": [r.episode_id for r in results],
                    "dataset_episodes": done.kept,
                }
            )
        )
    return 0 if done.kept else 1


@dataclass(frozen=True, kw_only=True)
class VariantsConfig(VariantsRequest):
    data: Path | None = field(default=None, metadata=DATA)
    json: bool = field(default=False, metadata=JSON)


def run_variants(cfg: VariantsConfig) -> int:
    from backend import store as st
    from backend.workflows.service import variants

    request = request_of(VariantsRequest, cfg)

    def report(k: int, total: int, succeeded: int) -> None:
        log.info("replayed %d/%d (%d succeeded)", k, total, succeeded)

    with open_store(cfg.data) as store:
        try:
            done = variants(store, request, on_replay=report)
        except st.NoActiveCalibration as exc:
            raise ConfigError(str(exc)) from None
    print(
        f"{done.succeeded}/{done.replays} {request.variant} replays succeeded"
        + (f"; dataset {done.dataset!r} ({len(done.episodes)} replays)" if done.dataset else "")
    )
    if cfg.json:
        print(
            json.dumps(
                {
                    "dataset": done.dataset,
                    "episodes": done.episodes,
                    "replays": done.replays,
                    "succeeded": done.succeeded,
                }
            )
        )
    return 0 if done.episodes else 1
