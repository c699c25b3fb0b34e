"""``sts-studio experiment replay-fm``: replay success and force error with and without
force matching, on the twin with scripted demos (the paper's replay comparison)."""

from __future__ import annotations

import json
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from studio.configs import ConfigError


@dataclass
class ReplayFmConfig:
    demos: int = field(default=20, metadata={"help": "scripted demos per task"})
    tasks: tuple[str, ...] = field(
        default=("FlatHandleOpen", "FlatHandleClose", "GlassKnobOpen", "GlassKnobClose"),
        metadata={"help": "tasks to run"},
    )
    seed: int = field(default=0, metadata={"help": "first demo seed"})
    data: Path | None = field(
        default=None,
        metadata={"help": "data folder to keep the episodes (default: a temporary one)"},
    )
    json: bool = field(default=False, metadata={"help": "print one JSON object as the last line"})

    def __post_init__(self) -> None:
        from sim.tasks import TASKS

        if self.demos < 1:
            raise ConfigError(f"--demos must be a positive count, got {self.demos}")
        bad = [t for t in self.tasks if t not in TASKS]
        if bad:
            raise ConfigError(f"unknown tasks {bad}; valid tasks: {', '.join(TASKS)}")


def true_normal_force(store, episode_id: int) -> np.ndarray:
    """(T,) N the twin's true normal force on the membrane per step of an episode (its
    recorded ground truth; NaN for steps without one)."""
    from backend import store as st

    out = []
    for step in st.get_steps(store, episode_id=episode_id):
        wrench = (step.ground_truth or {}).get("wrench")
        out.append(max(-float(wrench[2]), 0.0) if wrench is not None else np.nan)
    return np.array(out)


def run(cfg: ReplayFmConfig) -> int:
    from backend import store as st
    from backend.workflows.calibrate import calibration_program, store_calibration
    from backend.workflows.cli import collect_demos, force_error, relative_error, replay_dataset
    from backend.workflows.headless import HeadlessRig
    from backend.workflows.replay import RawDemo

    tmp = None
    if cfg.data is None:
        tmp = tempfile.TemporaryDirectory(prefix="sts-replay-fm-")
        data = Path(tmp.name)
    else:
        data = Path(cfg.data)
        data.mkdir(parents=True, exist_ok=True)
    store = st.Store.open_in(data)
    rig = HeadlessRig(store=store)
    t0 = time.perf_counter()
    try:
        cal_run = rig.run(calibration_program)
        store_calibration(store, cal_run, accept=True)
        tasks: dict[str, dict] = {}
        for task in cfg.tasks:
            demos = collect_demos(rig, task, range(cfg.seed, cfg.seed + cfg.demos))
            raw_ids = [d.episode_id for d in demos if d.outcome == "success"]
            row: dict[str, float | int] = {
                "raw_success": len(raw_ids) / len(demos),
                "demos": len(raw_ids),
            }
            # each raw demo read once, for both replay settings
            raws = {rid: RawDemo.from_store(store, rid) for rid in raw_ids}
            raw_truth = {rid: true_normal_force(store, rid) for rid in raw_ids}
            for name, fm in (("fm", True), ("nofm", False)):
                results = replay_dataset(rig, store, raw_ids, fm=fm, labels="first_contact")
                errors, true_errors = [], []
                for rid, res in results:
                    raw = raws[rid]
                    errors.append(force_error(raw.wrench, raw.contact, res.wrench))
                    if res.episode_id is not None:
                        replay_truth = true_normal_force(store, res.episode_id)
                        true_errors.append(
                            relative_error(raw_truth[rid], replay_truth, raw.contact)
                        )
                row[f"{name}_success"] = (
                    float(np.mean([r.outcome == "success" for _, r in results])) if results else 0.0
                )
                row[f"{name}_force_error"] = float(np.nanmean(errors)) if errors else float("nan")
                # the same error on the twin's true normal force: sensing vs actuation
                row[f"{name}_true_force_error"] = (
                    float(np.nanmean(true_errors)) if true_errors else float("nan")
                )
            tasks[task] = row
            print(
                f"{task:16s} raw {row['raw_success']:.0%}  FM success {row['fm_success']:.0%} "
                f"error {row['fm_force_error']:.3f} (true {row['fm_true_force_error']:.3f})   "
                f"no-FM success {row['nofm_success']:.0%} error {row['nofm_force_error']:.3f} "
                f"(true {row['nofm_true_force_error']:.3f})   ({row['demos']} demos)"
            )
    finally:
        rig.close()
        store.close()
        if tmp is not None:
            tmp.cleanup()
    result = {
        "tasks": {
            t: {k: round(v, 4) if isinstance(v, float) else v for k, v in r.items()}
            for t, r in tasks.items()
        },
        "calibration_r2": {a: r["r2"] for a, r in cal_run.report().items()},
        "wall_s": round(time.perf_counter() - t0, 1),
    }
    if cfg.json:
        print(json.dumps(result))
    return 0
