"""The data every cell of an experiment shares, made once and reused by reruns.

As in the paper: the raw demos are collected once per task, the sensor is calibrated
once, and the demos are replayed once per (variant, mode handling); each cell trains on
the first N episodes of its dataset. Everything is named after the experiment, so a
rerun finds what an earlier run made (a dataset that exists is reused as it is):

- ``<name>.<task>.raw``: the task's successful scripted raw demos, seeds from
  ``demo_seed`` on, until the largest demo count is reached (or twice that many tries);
- ``<name>.<task>.<variant>.<mode>``: the replays of those demos. A variant in
  ``keep_failed`` keeps every complete replay, failed ones included, and its dataset's
  description says so; the others keep their successes.

The calibration is the store's active one when there is one (its id is recorded), else
one is run (``full`` or ``quick``) and made active.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any

from backend import store as st
from models.experiments.spec import ExperimentSpec

log = logging.getLogger(__name__)


class ExperimentCancelled(RuntimeError):
    """The experiment was asked to stop."""


@dataclass(frozen=True)
class DatasetInfo:
    name: str
    task: str
    variant: str  # "raw", "fm" or "nofm"
    mode: str | None
    episodes: int
    failed_kept: int  # failed replays in it (keep_failed)
    replays: int  # replays made (0 for raw: demos tried)
    keeps: str  # "successes" or "all complete replays"

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def raw_name(spec: ExperimentSpec, task: str) -> str:
    return f"{spec.name}.{task}.raw"


def dataset_name(spec: ExperimentSpec, task: str, variant: str, mode: str) -> str:
    return f"{spec.name}.{task}.{variant}.{mode}"


def _existing(store: st.Store, name: str) -> list[int] | None:
    try:
        return st.resolve_dataset(store, name=name)
    except st.NotFound:
        return None


def _labels(spec: ExperimentSpec, variant: str, mode: str) -> str:
    if mode != "switch":
        return mode  # "tactile" / "visual": held throughout
    if spec.labels == "copy":  # the FM replays switch at first contact, the others copy it
        return "first_contact" if variant == "fm" else "copy"
    return "first_contact"


def prepare(
    store: st.Store,
    spec: ExperimentSpec,
    *,
    say: Callable[[str], None] = print,
    should_stop: Callable[[], bool] | None = None,
) -> dict[str, Any]:
    """Make (or find) the experiment's calibration and datasets; returns ``{"calibration_id",
    "datasets": {name: DatasetInfo dict}}``."""
    from backend.workflows.calibration_run import (
        CalibrationRunConfig,
        calibration_program,
        store_calibration,
    )
    from backend.workflows.headless import HeadlessRig
    from backend.workflows.service import collect_demos, replay_dataset

    def check_stop() -> None:
        if should_stop is not None and should_stop():
            raise ExperimentCancelled("cancelled while preparing the data")

    rig = None
    out: dict[str, DatasetInfo] = {}
    try:
        cal = st.active_calibration(store) if "fm" in spec.variants else None
        cal_id = None if cal is None else cal.id
        if cal is None and "fm" in spec.variants:
            rig = rig or HeadlessRig(store=store)
            cfg = (
                CalibrationRunConfig(presses=2, shear_sets=1, twist_sets=1)
                if spec.calibration == "quick"
                else CalibrationRunConfig()
            )
            say(f"calibrating ({spec.calibration}) ...")
            cal_id = store_calibration(store, rig.run(calibration_program, cfg), accept=True)
            say(f"calibration {cal_id} made active")
        want = max(spec.demos)
        for task in spec.tasks:
            name = raw_name(spec, task)
            raw_ids = _existing(store, name)
            tried = 0
            if raw_ids is None:
                rig = rig or HeadlessRig(store=store)
                raw_ids = []
                for seed in spec.demo_seeds():
                    check_stop()
                    (res,) = collect_demos(rig, task, [seed], spec.skill_noise)
                    tried += 1
                    if res.outcome == "success" and res.episode_id is not None:
                        raw_ids.append(res.episode_id)
                    if len(raw_ids) >= want:
                        break
                if not raw_ids:
                    raise RuntimeError(
                        f"no scripted demo of {task} succeeded in {tried} tries (seeds "
                        f"{spec.demo_seed}..{spec.demo_seed + tried - 1})"
                    )
                st.create_dataset(
                    store,
                    name=name,
                    episode_ids=raw_ids,
                    description=f"experiment {spec.name}: {len(raw_ids)} successful scripted "
                    f"raw demos of {task} in {tried} tries",
                )
                say(f"{task}: {len(raw_ids)} raw demos from {tried} tries -> {name}")
            out[name] = DatasetInfo(name, task, "raw", None, len(raw_ids), 0, 0, "successes")
            if len(raw_ids) < want:
                say(f"{task}: only {len(raw_ids)} raw demos; larger demo counts use them all")
            for variant in spec.variants:
                for mode in spec.modes:
                    dname = dataset_name(spec, task, variant, mode)
                    keep_all = variant in spec.keep_failed
                    keeps = "all complete replays" if keep_all else "successes"
                    ids = _existing(store, dname)
                    if ids is not None:
                        failed = sum(
                            st.get_episode(store, episode_id=i).outcome != "success" for i in ids
                        )
                        out[dname] = DatasetInfo(
                            dname, task, variant, mode, len(ids), failed, 0, keeps
                        )
                        continue
                    check_stop()
                    rig = rig or HeadlessRig(store=store)
                    labels = _labels(spec, variant, mode)
                    results = replay_dataset(rig, store, raw_ids, fm=variant == "fm", labels=labels)
                    ok = [r.episode_id for _, r in results if r.outcome == "success"]
                    failed_ids = [
                        r.episode_id
                        for _, r in results
                        if r.outcome == "failure" and r.episode_id is not None
                    ]
                    ids = [
                        r.episode_id
                        for _, r in results
                        if r.episode_id is not None
                        and (r.outcome == "success" or (keep_all and r.outcome == "failure"))
                    ]
                    if not ids:
                        raise RuntimeError(
                            f"no usable {variant} replay of {task} ({mode}): "
                            f"{[r.reason for _, r in results]}"
                        )
                    kept_failed = len(failed_ids) if keep_all else 0
                    st.create_dataset(
                        store,
                        name=dname,
                        episode_ids=ids,
                        description=(
                            f"experiment {spec.name}: {variant} replays of {raw_name(spec, task)} "
                            f"({mode}, labels {labels}); keeps {keeps}: {len(ok)} succeeded, "
                            f"{len(failed_ids)} failed"
                            + (
                                ", the failed kept (suboptimal data, as in the paper)"
                                if keep_all
                                else ""
                            )
                        ),
                    )
                    info = DatasetInfo(
                        dname, task, variant, mode, len(ids), kept_failed, len(results), keeps
                    )
                    out[dname] = info
                    say(
                        f"{task}: {variant}/{mode} replays {len(ok)}/{len(results)} succeeded; "
                        f"dataset {dname} keeps {keeps} ({len(ids)} episodes)"
                    )
    finally:
        if rig is not None:
            rig.close()
    return {"calibration_id": cal_id, "datasets": {k: v.to_dict() for k, v in out.items()}}
