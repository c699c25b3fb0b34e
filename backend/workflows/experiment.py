"""``sts-studio experiment replay-fm``: replay success and force error with and without
force matching, on the twin with scripted demos (the paper's replay comparison).

``--sweep PARAM=V1,V2,...`` runs the whole experiment (calibration, demos, replays) once
per value of one of the twin's uncertain physics parameters (:mod:`sim.physics_domain`)
on a fresh twin, prints the table per value and one summary row per value, and writes
a PNG of FM and plain replay success against the parameter, one panel per task.
"""

from __future__ import annotations

import json
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from backend.workflows.requests import ReplayFmRequest, parse_sweep
from sim.configs import ConfigError


@dataclass(frozen=True, kw_only=True)
class ReplayFmConfig(ReplayFmRequest):
    """The experiment's request plus where its episodes, plot and JSON go."""

    data: Path | None = field(
        default=None,
        metadata={"help": "data folder to keep the episodes (default: a temporary one)"},
    )
    plot: Path | None = field(
        default=None,
        metadata={"help": "the sweep's PNG (default: replay-fm-sweep-PARAM.png here)"},
    )
    json: bool = field(default=False, metadata={"help": "print one JSON object as the last line"})

    def __post_init__(self) -> None:
        if self.plot is not None and not Path(self.plot).parent.is_dir():
            # checked now, not after the sweep's runs
            raise ConfigError(
                f"--plot {self.plot}: folder {Path(self.plot).parent} does not exist; "
                "give a path in an existing folder"
            )
        super().__post_init__()


def true_normal_force(store, episode_id: int) -> np.ndarray:
    """(T,) N the twin's true normal force on the membrane per step of an episode (its
    recorded ground truth; NaN for steps without one)."""
    from backend import store as st

    out = []
    for step in st.get_steps(store, episode_id=episode_id):
        wrench = (step.ground_truth or {}).get("wrench")
        out.append(max(-float(wrench[2]), 0.0) if wrench is not None else np.nan)
    return np.array(out)


def measure(cfg: ReplayFmConfig, physics: dict[str, float] | None = None, calibration=None) -> dict:
    """One run of the experiment on a fresh twin with ``physics`` values set
    (:func:`sim.physics_domain.apply`); prints a line per task, returns the result.
    ``calibration``: a CalibrationRun to reuse instead of calibrating (the result's
    ``calibration_run`` is the one used)."""
    from backend import store as st
    from backend.workflows.calibration_run import calibration_program, store_calibration
    from backend.workflows.headless import HeadlessRig
    from backend.workflows.replay import RawDemo
    from backend.workflows.service import (
        collect_demos,
        force_error,
        relative_error,
        replay_dataset,
    )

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
        if physics:
            from backend.rig.twin_robot import TwinRobot
            from sim.physics_domain import apply

            backend = rig.backend
            assert isinstance(backend, TwinRobot) and backend.twin is not None
            apply(backend.twin, physics)
        cal_run = calibration if calibration is not None else rig.run(calibration_program)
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
        "physics": dict(physics or {}),
        "wall_s": round(time.perf_counter() - t0, 1),
    }
    result["calibration_run"] = cal_run
    return result


def run(cfg: ReplayFmConfig) -> int:
    if cfg.sweep is None:
        result = measure(cfg)
        del result["calibration_run"]
    else:
        result = {"sweep": sweep(cfg)}
    if cfg.json:
        print(json.dumps(result))
    return 0


def sweep(cfg: ReplayFmConfig) -> dict:
    """The experiment once per value of ``cfg.sweep``; prints one row per value and
    writes the sensitivity PNG. A parameter that cannot change the calibration (the
    hinges', the handle's friction) is swept with one calibration. Returns ``{"parameter", "unit", "nominal", "rows":
    [{"value", "tasks", "calibration_r2"}], "plot"}``."""
    from backend.workflows.plots import sensitivity_png
    from sim.physics_domain import parameter

    assert cfg.sweep is not None
    name, values = parse_sweep(cfg.sweep)
    p = parameter(name)
    rows = []
    calibration = None
    for value in values:
        print(f"--- {name} = {value:g} {p.unit}")
        res = measure(cfg, {name: value}, calibration)
        if not p.touches_calibration:  # the hinges cannot change the sensor's calibration
            calibration = res["calibration_run"]
        rows.append(
            {"value": value, "tasks": res["tasks"], "calibration_r2": res["calibration_r2"]}
        )
    print(f"{name} ({p.unit}; nominal {p.nominal:g}): FM / plain replay success per task")
    for row in rows:
        cells = "  ".join(
            f"{t} {r['fm_success']:.0%}/{r['nofm_success']:.0%} (F~z err {r['fm_force_error']:.2f})"
            for t, r in row["tasks"].items()
        )
        print(f"{name}={row['value']:g}  {cells}")
    panels = {
        t: {
            "FM": [row["tasks"][t]["fm_success"] for row in rows],
            "plain": [row["tasks"][t]["nofm_success"] for row in rows],
        }
        for t in cfg.tasks
    }
    png = sensitivity_png(values, panels, xlabel=f"{name} ({p.unit}); success", nominal=p.nominal)
    path = Path(cfg.plot) if cfg.plot is not None else Path(f"replay-fm-sweep-{name}.png")
    path.write_bytes(png)
    print(f"sensitivity plot: {path}")
    return {
        "parameter": name,
        "unit": p.unit,
        "nominal": p.nominal,
        "rows": rows,
        "plot": str(path),
    }
