"""``sts-studio experiment run (SPEC | --preset NAME)`` and ``sts-studio experiment report NAME``."""

from __future__ import annotations

import dataclasses
import json
import logging
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from backend import store as st
from backend.datadir import default_data_dir
from models.experiments.spec import PRESETS, ExperimentSpec, preset
from models.request import RequestError
from sim.configs import ConfigError

log = logging.getLogger(__name__)


@dataclass(frozen=True, kw_only=True)
class ExperimentRunConfig:
    spec: Path | None = field(
        default=None,
        metadata={"help": "experiment spec file (.toml or .json)", "positional": True},
    )
    preset: str | None = field(
        default=None, metadata={"help": f"a preset instead of a file: {', '.join(PRESETS)}"}
    )
    name: str | None = field(default=None, metadata={"help": "rename the preset's experiment"})
    executor: Literal["local", "ray"] = field(
        default="local", metadata={"help": "local job processes, or Ray tasks"}
    )
    workers: int | None = field(
        default=None, metadata={"help": "local cells at a time (default: cores / 2)"}
    )
    address: str | None = field(
        default=None,
        metadata={"help": "Ray cluster address (default: $RAY_ADDRESS or a local Ray)"},
    )
    retry_failed: bool = field(default=False, metadata={"help": "run failed cells again"})
    dry_run: bool = field(default=False, metadata={"help": "say what would run, run nothing"})
    data: Path | None = field(default=None, metadata={"help": "data folder"})
    json: bool = field(default=False, metadata={"help": "print one JSON object as the last line"})

    def __post_init__(self) -> None:
        if (self.spec is None) == (self.preset is None):
            raise ConfigError(
                "give a spec file or --preset NAME (one of them); presets: " + ", ".join(PRESETS)
            )
        if self.workers is not None and not 1 <= self.workers <= 256:
            raise ConfigError(f"--workers {self.workers}: give 1 to 256")

    def load_spec(self) -> ExperimentSpec:
        if self.preset is not None:
            return preset(self.preset, **({"name": self.name} if self.name else {}))
        spec = ExperimentSpec.from_file(self.spec)  # type: ignore[arg-type]
        return dataclasses.replace(spec, name=self.name) if self.name else spec


@dataclass(frozen=True, kw_only=True)
class ExperimentReportConfig:
    name: str = field(metadata={"help": "experiment name", "positional": True})
    data: Path | None = field(default=None, metadata={"help": "data folder"})
    json: bool = field(default=False, metadata={"help": "print one JSON object as the last line"})


def _pct(x: float | None) -> str:
    return "  -  " if x is None else f"{100 * x:4.0f}%"


def print_report(report: dict[str, Any]) -> None:
    print(
        f"experiment {report['experiment']}: {report['succeeded']}/{report['total']} cells "
        f"succeeded, {report['failed']} failed"
    )
    print(
        f"{'task':16} {'variant':7} {'observations':14} {'mode':7} {'demos':>5} "
        f"{'seeds':>5} {'success':>8} {'std':>6} {'95% CI':>7}"
    )
    for g in report["groups"]:
        std = "   -  " if g["std"] is None else f"{100 * g['std']:5.1f}"
        ci = "    -  " if g["ci95"] is None else f"±{100 * g['ci95']:5.1f}"
        print(
            f"{g['task']:16} {g['variant']:7} {g['observations']:14} {g['mode']:7} "
            f"{g['demos']:>5} {g['seeds']:>5} {_pct(g['mean']):>8} {std:>6} {ci:>7}"
        )
    for name, eff in report["effects"].items():
        if eff is None:
            continue
        per = ", ".join(f"{t} {100 * d:+.1f}" for t, d in eff["per_task"].items())
        print(f"effect {name}: {100 * eff['mean']:+.1f} points on average ({per})")
    for c in report["cells"]:
        if c["status"] == "failed":
            print(
                f"FAILED {c['task']}/{c['variant']}/{c['observations']}/{c['mode']}/"
                f"{c['demos']} demos/seed {c['seed']} (job {c['job_id']}): {c['error']}"
            )
    for task, sources in report["switch_timing"].items():
        for source, v in sources.items():
            print(
                f"switch timing {task} {source}: n {v['n']}, median {v['median']:+.1f} "
                f"steps from true contact, {100 * v['within_2']:.0f}% within 2 steps"
            )
    for name, path in report["figures"].items():
        print(f"figure {name}: {path}")


def json_summary(report: dict[str, Any]) -> dict[str, Any]:
    keys = (
        "task",
        "variant",
        "observations",
        "mode",
        "demos",
        "seed",
        "status",
        "success_rate",
        "episodes",
        "model_id",
        "job_id",
        "error",
    )
    return {
        "experiment": report["experiment"],
        "cells": [{k: c[k] for k in keys} for c in report["cells"]],
        "groups": report["groups"],
        "effects": report["effects"],
        "switch_timing": report["switch_timing"],
        "figures": report["figures"],
        **{k: report[k] for k in ("job_id", "ran", "skipped", "wall_s") if k in report},
    }


def run(config: ExperimentRunConfig) -> int:
    from models.experiments.run import plan, run_experiment

    try:
        spec = config.load_spec()
    except RequestError as exc:
        raise ConfigError(str(exc)) from None
    data_dir = Path(config.data) if config.data else default_data_dir()
    with st.Store.open_in(data_dir) as store:
        if config.dry_run:
            todo = plan(store, spec, retry_failed=config.retry_failed)
            print(
                f"{spec.name}: {len(spec.cells())} cells; would run {len(todo['run'])}, "
                f"{len(todo['done'])} done, {len(todo['failed'])} failed earlier"
            )
            for key in todo["run"]:
                print(f"  run {key}")
            if config.json:
                print(json.dumps({"experiment": spec.name, **todo}))
            return 0
        try:
            report = run_experiment(
                store,
                data_dir,
                spec,
                executor=config.executor,
                workers=config.workers,
                address=config.address,
                retry_failed=config.retry_failed,
            )
        except KeyboardInterrupt:
            print("experiment interrupted: finished cells are kept; run it again to go on")
            return 130
    print_report(report)
    print(f"{report['ran']} cells run, {report['skipped']} skipped, {report['wall_s']:.0f} s")
    if config.json:
        print(json.dumps(json_summary(report)))
    return 1 if report["failed"] and report["failed"] == report["total"] else 0


def report(config: ExperimentReportConfig) -> int:
    from models.experiments.report import build_report
    from models.experiments.run import cell_jobs, latest_spec

    data_dir = Path(config.data) if config.data else default_data_dir()
    with st.Store.open_in(data_dir) as store:
        try:
            spec = latest_spec(store, config.name)
        except RequestError as exc:
            raise ConfigError(str(exc)) from None
        rep = build_report(store, spec, cell_jobs(store, spec.name), data_dir=data_dir)
    print_report(rep)
    if config.json:
        print(json.dumps(json_summary(rep)))
    return 0
