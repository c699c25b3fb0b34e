"""Headless command-line workflows on the twin: collect, calibrate, replay (DESIGN.md §6).

Each command opens the store under ``--data``, runs rig programs through
:class:`backend.workflows.headless.HeadlessRig` and prints a readable summary (and, with
``--json``, one JSON object as the last line). An episode the twin fails is aborted with
the error and kept (outcome ``aborted`` in the results, counted as ``twin_failures``);
the command goes on with the next one.
"""

from __future__ import annotations

import json
import logging
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal, cast

import numpy as np

from sim.configs import ConfigError

log = logging.getLogger(__name__)


def _data_dir(data: Path | None) -> Path:
    from backend.datadir import default_data_dir

    path = Path(data) if data is not None else default_data_dir()
    path.mkdir(parents=True, exist_ok=True)
    return path


def _check_task(task: str) -> None:
    from sim.tasks import TASKS

    if task not in TASKS:
        raise ConfigError(f"unknown task {task!r}; valid tasks: {', '.join(TASKS)}")


@dataclass
class CollectConfig:
    task: str = field(default="GlassKnobOpen", metadata={"help": "task to demonstrate"})
    demos: int = field(default=20, metadata={"help": "number of scripted demos"})
    seed: int = field(default=0, metadata={"help": "first seed (seeds seed .. seed+demos-1)"})
    dataset: str | None = field(
        default=None, metadata={"help": "dataset name (default raw-<task>)"}
    )
    skill_noise: float = field(default=0.3, metadata={"help": "scripted human's skill noise, 0..1"})
    keep_failed: bool = field(
        default=False, metadata={"help": "also put failed demos in the dataset"}
    )
    physics_seed: int | None = field(
        default=None,
        metadata={
            "help": "draw the twin's uncertain physics (sim.physics_domain) per demo from "
            "this seed, recorded with each episode (default: nominal physics)"
        },
    )
    data: Path | None = field(default=None, metadata={"help": "data folder"})
    json: bool = field(default=False, metadata={"help": "print one JSON object as the last line"})

    def __post_init__(self) -> None:
        _check_task(self.task)
        if self.demos < 1:
            raise ConfigError(f"--demos must be a positive count, got {self.demos}")
        if not 0.0 <= self.skill_noise <= 1.0:
            raise ConfigError("--skill-noise must be between 0 and 1")


def collect_demos(
    rig, task: str, seeds, skill_noise: float = 0.3, physics_seed: int | None = None
) -> list:
    """Teach one scripted raw demo per seed on the twin; returns the TeachResults (outcome
    ``aborted`` for a demo the twin failed).

    physics_seed: None keeps the twin's physics; a number draws the uncertain physics
    (:func:`sim.physics_domain.draw`) per demo from (physics_seed, demo seed), applies it
    and records it in the episode's settings (``physics``: ``{"seed", "values"}``).
    """
    from backend.workflows.headless import EpisodeFailed
    from backend.workflows.teach import ScriptedHand, TeachResult, TeachSettings, teach_program
    from sim import physics_domain
    from sim.demonstrator import DemoConfig
    from sim.errors import SimError

    results = []
    for seed in seeds:
        try:
            physics = physics_domain.draw_and_apply(rig.backend.twin, physics_seed, seed)
            teach = TeachSettings(physics=physics)
            rig.backend.reset_task(task, seed)
            hand = ScriptedHand(rig.backend.twin, task, seed, DemoConfig(skill_noise=skill_noise))
            results.append(rig.run(teach_program, task, seed=seed, hand=hand, settings=teach))
        except EpisodeFailed as exc:
            results.append(TeachResult(exc.episode_id, exc.steps, "aborted", exc.reason))
        except SimError as exc:  # the reset before the program
            results.append(TeachResult(None, 0, "aborted", f"the twin failed: {exc}"))
    return results


def twin_failures(results) -> int:
    """How many of the results (TeachResult, ReplayResult) the twin failed."""
    return sum(r.outcome == "aborted" for r in results)


def run_collect(cfg: CollectConfig) -> int:
    from backend import store as st
    from backend.workflows.headless import HeadlessRig

    store = st.Store.open_in(_data_dir(cfg.data))
    rig = HeadlessRig(store=store)
    try:
        results = collect_demos(
            rig,
            cfg.task,
            range(cfg.seed, cfg.seed + cfg.demos),
            cfg.skill_noise,
            physics_seed=cfg.physics_seed,
        )
    finally:
        rig.close()
    ids = [
        r.episode_id
        for r in results
        if r.episode_id is not None and (cfg.keep_failed or r.outcome == "success")
    ]
    name = cfg.dataset or f"raw-{cfg.task}"
    if not ids:
        print(f"no usable demos of {cfg.task}; nothing stored as a dataset")
        return 1
    ds = st.create_dataset(
        store,
        name=name,
        episode_ids=ids,
        description=f"{len(ids)} scripted raw demos of {cfg.task}",
    )
    ok = sum(r.outcome == "success" for r in results)
    failed = twin_failures(results)
    print(
        f"{cfg.task}: {ok}/{len(results)} scripted demos succeeded; dataset {ds.name!r} holds {len(ids)} episodes"
        + (f"; {failed} failed in the twin (aborted, kept for review)" if failed else "")
    )
    if cfg.json:
        print(
            json.dumps(
                {
                    "dataset": ds.name,
                    "episodes": ids,
                    "success": ok,
                    "demos": len(results),
                    "twin_failures": failed,
                }
            )
        )
    return 0


@dataclass
class CalibrateConfig:
    seed: int = field(default=0, metadata={"help": "seed of the start perturbations"})
    accept: bool = field(default=True, metadata={"help": "make the fit the active calibration"})
    axes: tuple[Literal["x", "y", "z", "tz"], ...] = field(
        default=("z",), metadata={"help": "force-matched axes"}
    )
    data: Path | None = field(default=None, metadata={"help": "data folder"})
    json: bool = field(default=False, metadata={"help": "print one JSON object as the last line"})


def run_calibrate(cfg: CalibrateConfig) -> int:
    from backend import store as st
    from backend.workflows.calibrate import (
        CalibrationRunConfig,
        calibration_program,
        store_calibration,
    )
    from backend.workflows.calibration import CalibrationRefused
    from backend.workflows.headless import EpisodeFailed, HeadlessRig

    store = st.Store.open_in(_data_dir(cfg.data))
    rig = HeadlessRig(store=store)
    try:
        run = rig.run(
            calibration_program, CalibrationRunConfig(seed=cfg.seed, matched_axes=tuple(cfg.axes))
        )
    except CalibrationRefused as exc:
        print(f"calibration refused: {exc}")
        return 2
    except EpisodeFailed as exc:
        print(f"calibration aborted, nothing stored as a calibration: {exc.reason}")
        return 1
    finally:
        rig.close()
    cal_id = store_calibration(store, run, accept=cfg.accept)
    report = run.report()
    for axis, r in report.items():
        print(
            f"{axis:>3}: R2 {r['r2']:.4f}  {r['kind']:9s} slope {r['slope']:.4g}  e in [{r['e_range'][0]:.4f}, {r['e_range'][1]:.4f}]  n={r['n']}"
        )
    print(f"calibration {cal_id} stored{' and active' if cfg.accept else ''}")
    if cfg.json:
        print(json.dumps({"calibration_id": cal_id, "active": cfg.accept, "fits": report}))
    return 0


@dataclass
class ReplayConfig:
    dataset: str = field(metadata={"help": "dataset of raw demos to replay", "positional": True})
    fm: bool = field(default=True, metadata={"help": "force matching with the active calibration"})
    labels: Literal["first_contact", "copy", "tactile", "visual"] = field(
        default="first_contact",
        metadata={"help": "where the mode-switch label comes from (or a fixed mode)"},
    )
    out: str | None = field(default=None, metadata={"help": "name of the dataset of replays"})
    data: Path | None = field(default=None, metadata={"help": "data folder"})
    json: bool = field(default=False, metadata={"help": "print one JSON object as the last line"})


def replay_dataset(rig, store, raw_ids, *, fm: bool, labels: str):
    """Replay each raw demo; returns [(raw id, ReplayResult)]. ``copy`` takes the switch
    step of the newest earlier replay of the same raw demo that switched."""
    from backend import store as st
    from backend.workflows.calibration import Calibration
    from backend.workflows.headless import EpisodeFailed
    from backend.workflows.replay import (
        LabelSource,
        RawDemo,
        ReplayResult,
        replay_program,
        switch_step_for,
    )

    calibration, cal_id = None, None
    if fm:
        active = st.active_calibration(store)
        if active is None:
            raise ConfigError(
                "force matching needs an active calibration; run `sts-studio calibrate` first or pass --no-fm"
            )
        calibration, cal_id = Calibration.from_dict(active.params), active.id
    out = []
    for rid in raw_ids:
        raw = RawDemo.from_store(store, rid)
        copied = _copied_switch(store, rid) if labels == "copy" else None
        switch = (
            switch_step_for(cast(LabelSource, labels), raw, copied)
            if labels in ("first_contact", "copy")
            else None
        )
        try:
            res = rig.run(
                replay_program,
                raw,
                calibration=calibration,
                calibration_id=cal_id,
                labels=labels,
                switch_at=switch,
            )
        except EpisodeFailed as exc:
            res = ReplayResult(exc.episode_id, "aborted", exc.reason, None, np.zeros((0, 4)))
        out.append((rid, res))
    return out


def _copied_switch(store, raw_id: int) -> int:
    from backend import store as st

    page = st.list_episodes(store, kind="replay", parent_id=raw_id, order="newest", limit=50)
    for ep in page.items:  # the newest replay with a switch, as corrected in Review if it was
        step = st.effective_switch_step(store, episode_id=ep.id)
        if step is not None:
            return step
    raise ConfigError(
        f"label source 'copy': raw demo {raw_id} has no earlier replay with a mode switch"
    )


def run_replay(cfg: ReplayConfig) -> int:
    from backend import store as st
    from backend.workflows.headless import HeadlessRig

    store = st.Store.open_in(_data_dir(cfg.data))
    try:
        raw_ids = st.resolve_dataset(store, name=cfg.dataset)
    except st.NotFound as exc:
        raise ConfigError(str(exc)) from None
    if not raw_ids:
        raise ConfigError(f"dataset {cfg.dataset!r} has no usable episodes")
    rig = HeadlessRig(store=store)
    try:
        results = replay_dataset(rig, store, raw_ids, fm=cfg.fm, labels=cfg.labels)
    finally:
        rig.close()
    ids = [r.episode_id for _, r in results if r.outcome == "success"]
    name = cfg.out or f"{cfg.dataset}-{'fm' if cfg.fm else 'nofm'}-{cfg.labels}"
    ok = len(ids)
    failed = twin_failures([r for _, r in results])
    print(
        f"{ok}/{len(results)} replays succeeded ({'force matching' if cfg.fm else 'no force matching'}, labels {cfg.labels})"
        + (f"; {failed} failed in the twin (aborted, kept for review)" if failed else "")
    )
    ds = None
    if ids:
        ds = st.create_dataset(
            store, name=name, episode_ids=ids, description=f"successful replays of {cfg.dataset}"
        )
        print(f"dataset {ds.name!r} holds {len(ids)} replays")
    if cfg.json:
        print(
            json.dumps(
                {
                    "dataset": None if ds is None else ds.name,
                    "success": ok,
                    "replays": len(results),
                    "twin_failures": failed,
                    "episodes": [r.episode_id for _, r in results],
                }
            )
        )
    return 0 if ids else 1


def relative_error(raw: np.ndarray, replay: np.ndarray, mask: np.ndarray) -> float:
    """sum |replay - raw| / sum |raw| over the ``mask`` steps (T,) that both series
    reached and that are finite in both; NaN when there are none."""
    n = min(len(raw), len(replay))
    m = np.asarray(mask[:n], bool) & np.isfinite(raw[:n]) & np.isfinite(replay[:n])
    if not m.any():
        return float("nan")
    a, b = raw[:n][m], replay[:n][m]
    return float(np.sum(np.abs(b - a)) / max(np.sum(np.abs(a)), 1e-12))


def force_error(
    raw_wrench: np.ndarray, raw_contact: np.ndarray, replay_wrench: np.ndarray
) -> float:
    """Relative error of the replay's F~z against the raw demo's over the raw demo's
    in-contact steps: sum |F~z_rep - F~z_raw| / sum |F~z_raw| (steps the replay did not
    reach, because it ended early, are left out)."""
    return relative_error(raw_wrench[:, 2], replay_wrench[:, 2], raw_contact)
