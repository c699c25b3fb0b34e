"""``sts-studio bench sensor``: speed and force fidelity of the simulated STS.

Timing (median ms per frame, this machine): ``visual_ms`` and ``tactile_ms`` are
:meth:`StsSimulator.render` in each mode (deformation, GL render, drawing),
``processing_ms`` is backend/sts's :class:`StsProcessor` on the tactile frames.
Fidelity: R^2 of the processed F~ against K e of the twin's impedance controller
(tool frame) over scripted sweeps against a fixed glass-knob-like sphere
(:mod:`backend.sts.sweeps`): normal (F~z vs K e_z over presses, two-segment piecewise
linear, continuous, first segment through the origin), shear_x / shear_y (F~x, F~y vs
K e_x, K e_y in stuck shear, linear), torque (tau~z vs K e_rz over twists, linear).
``saturated_frames`` counts the frames in which a bound of the gel model acted
(:mod:`sim.sts.deformation`); inside the calibration range it should be 0.
"""

from __future__ import annotations

import json
import logging
import time
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from sim.configs import ConfigError

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class SensorBenchConfig:
    """Options of ``sts-studio bench sensor``."""

    press_mm: int = field(default=20, metadata={"help": "press sweep depth, 1 mm steps"})
    shear_press_mm: int = field(
        default=12, metadata={"help": "commanded press during shear and twist sweeps (mm)"}
    )
    shear_mm: int = field(default=4, metadata={"help": "shear each way, 1 mm steps"})
    twist_deg: int = field(default=12, metadata={"help": "twist each way, 1 degree steps"})
    settle_frames: int = field(default=4, metadata={"help": "0.1 s frames to settle per step"})
    runs: int = field(default=2, metadata={"help": "repetitions of each sweep"})
    visual_frames: int = field(default=60, metadata={"help": "visual-mode frames timed"})
    obj: Literal["sphere", "plate"] = field(
        default="sphere", metadata={"help": "fixed calibration object"}
    )
    seed: int = 0
    json: bool = field(default=False, metadata={"help": "print one JSON object as the last line"})

    def __post_init__(self) -> None:
        for name in (
            "press_mm",
            "shear_press_mm",
            "shear_mm",
            "twist_deg",
            "settle_frames",
            "runs",
        ):
            if getattr(self, name) < 1:
                raise ConfigError(
                    f"--{name.replace('_', '-')} must be >= 1, got {getattr(self, name)}"
                )
        if self.press_mm < 4:
            raise ConfigError(
                f"--press-mm must be >= 4 to fit the normal axis, got {self.press_mm}"
            )
        if self.visual_frames < 1:
            raise ConfigError(f"--visual-frames must be >= 1, got {self.visual_frames}")


def r2_score(y: np.ndarray, pred: np.ndarray) -> float:
    ss_tot = float(((y - y.mean()) ** 2).sum())
    if ss_tot <= 0:
        return float("nan")
    return 1.0 - float(((y - pred) ** 2).sum()) / ss_tot


def r2_linear(x: np.ndarray, y: np.ndarray) -> float:
    """R^2 of the least-squares line y = a x + b (nan for < 3 points)."""
    if len(x) < 3:
        return float("nan")
    a, b = np.polyfit(x, y, 1)
    return r2_score(y, a * x + b)


def r2_piecewise(x: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """Best (R^2, knee) of y = a x (x < knee), continuous second slope after the knee."""
    if len(x) < 4:
        return float("nan"), float("nan")
    best = (-np.inf, float("nan"))
    for knee in np.linspace(np.percentile(x, 10), np.percentile(x, 90), 40):
        basis = np.column_stack((x, np.maximum(x - knee, 0.0)))
        coef, *_ = np.linalg.lstsq(basis, y, rcond=None)
        r2 = r2_score(y, basis @ coef)
        if r2 > best[0]:
            best = (r2, float(knee))
    return best


def _measure(cfg: SensorBenchConfig) -> dict:
    from backend.sts.processor import StsProcessor
    from backend.sts.sweeps import SweepLog, SweepRunner, axis
    from sim.contact_bench import ContactBench
    from sim.sts.config import StsSimConfig
    from sim.sts.simulator import StsSimulator

    t_start = time.perf_counter()
    bench = ContactBench(cfg.obj)
    sensor = StsSimulator(bench.model, bench.twin.renderer, StsSimConfig(seed=cfg.seed))
    runner = SweepRunner(bench, sensor, StsProcessor())
    s = cfg.settle_frames
    press, shear_x, shear_y, twist = SweepLog(), SweepLog(), SweepLog(), SweepLog()
    for _ in range(4):
        runner.frame()  # reference frames at rest
    base = axis(2, cfg.shear_press_mm * 1e-3)
    for _ in range(cfg.runs):
        runner.path(np.zeros(6), axis(2, cfg.press_mm * 1e-3), cfg.press_mm, s, press)
        runner.lift(axis(2, cfg.press_mm * 1e-3), s)
        for i, logged, step in ((0, shear_x, 1e-3), (1, shear_y, 1e-3), (5, twist, np.radians(1))):
            n = cfg.twist_deg if i == 5 else cfg.shear_mm
            runner.path(np.zeros(6), base, cfg.shear_press_mm, 1)
            runner.hold(base, s)
            for sign in (1.0, -1.0):
                far = base + axis(i, sign * n * step)
                runner.path(base, far, n, s, logged)
                runner.path(far, base, n, s, logged)
            runner.lift(base, s)
    for _ in range(cfg.visual_frames):
        runner.frame("visual")

    ke, fw, _ = press.arrays()
    r2_normal, knee = r2_piecewise(ke[:, 2], fw[:, 2])
    ke, fw, slip = shear_x.arrays()
    r2_x = r2_linear(ke[~slip, 0], fw[~slip, 0])
    ke_y, fw_y, slip_y = shear_y.arrays()
    r2_y = r2_linear(ke_y[~slip_y, 1], fw_y[~slip_y, 1])
    ke_t, fw_t, _ = twist.arrays()
    r2_t = r2_linear(ke_t[:, 5], fw_t[:, 3])
    med = {k: float(np.median(v)) if v else float("nan") for k, v in runner.times.items()}
    return {
        "visual_ms": med["visual"],
        "tactile_ms": med["tactile"],
        "processing_ms": med["processing"],
        "total_ms": med["visual"] + med["tactile"] + med["processing"],
        "r2": {"normal": r2_normal, "shear_x": r2_x, "shear_y": r2_y, "torque": r2_t},
        "normal_knee_n": knee,
        "samples": {
            "normal": len(press.k_e),
            "shear_x": int((~slip).sum()),
            "shear_y": int((~slip_y).sum()),
            "torque": len(twist.k_e),
            "slipping_excluded": int(slip.sum() + slip_y.sum()),
        },
        "ranges": {
            "normal_n": [
                float(press.arrays()[0][:, 2].min()),
                float(press.arrays()[0][:, 2].max()),
            ],
            "shear_x_n": [float(ke[:, 0].min()), float(ke[:, 0].max())] if len(ke) else [],
            "shear_y_n": [float(ke_y[:, 1].min()), float(ke_y[:, 1].max())] if len(ke_y) else [],
            "torque_nm": [float(ke_t[:, 5].min()), float(ke_t[:, 5].max())] if len(ke_t) else [],
        },
        "frames": {k: len(v) for k, v in runner.times.items()},
        "saturated_frames": runner.saturated,
        # GL renders of the sensor camera done / skipped because nothing had moved
        "scene_renders": sensor.view.renders if sensor.view is not None else 0,
        "scene_reused": sensor.view.reused if sensor.view is not None else 0,
        "scene_render_ms": float(np.median(sensor.view.render_ms))
        if sensor.view is not None and sensor.view.render_ms
        else float("nan"),
        "object": cfg.obj,
        "wall_s": time.perf_counter() - t_start,
    }


def _table(result: dict) -> str:
    lines = ["simulated STS sensor (212 x 120), medians per frame on this machine", ""]
    lines.append(f"{'figure':<16}{'value':>10}  target")
    lines.append(f"{'visual_ms':<16}{result['visual_ms']:>10.2f}")
    lines.append(f"{'tactile_ms':<16}{result['tactile_ms']:>10.2f}")
    lines.append(f"{'processing_ms':<16}{result['processing_ms']:>10.2f}")
    lines.append(f"{'total_ms':<16}{result['total_ms']:>10.2f}  <= 5")
    lines.append(
        f"{'scene_render_ms':<16}{result['scene_render_ms']:>10.2f}  one GL render of the "
        f"sensor camera; {result['scene_renders']} done, {result['scene_reused']} skipped "
        "(nothing had moved)"
    )
    for k, target in (
        ("normal", ">= 0.97"),
        ("shear_x", ">= 0.97"),
        ("shear_y", ">= 0.97"),
        ("torque", ""),
    ):
        lines.append(f"{'r2.' + k:<16}{result['r2'][k]:>10.4f}  {target}")
    lines.append(
        f"{'saturated':<16}{result['saturated_frames']:>10}  frames where the gel model hit a bound"
    )
    lines.append("")
    lines.append(f"samples {result['samples']}, K e ranges {result['ranges']}")
    return "\n".join(lines)


def run(cfg: SensorBenchConfig) -> int:
    result = _measure(cfg)
    print(_table(result))
    if cfg.json:
        print(json.dumps(result, sort_keys=True))
    return 0
