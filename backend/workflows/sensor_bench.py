"""``sts-studio bench sensor``: speed and force fidelity of the simulated STS.

The motions are the calibration run's own (:func:`backend.workflows.calibration_run.
calibration_program`: presses, shears and twists against the locked glass knob, on a
headless rig), so the benchmark measures exactly what calibration and force matching
rely on, through the same rig core, STS processing and safety checks.

Timing (median ms per frame, this machine): ``visual_ms`` and ``tactile_ms`` are
:meth:`sim.sts.simulator.StsSimulator.render` in each mode (deformation, GL render,
drawing), ``processing_ms`` is :meth:`backend.sts.processor.StsProcessor.process` on the
tactile frames the rig processed; ``total_ms`` adds the three. Per frame as the rig
meets it: ``tactile_frame_ms`` (a tactile frame rendered and processed) and
``visual_moving_ms`` (a visual frame with the scene rendered afresh, as for a moving
finger; the ``visual_ms`` frames are taken with the finger still, so their scene is
reused). Fidelity: R^2 of the calibration's per-axis fits of F~
against the impedance error e (K e is e times the stiffness, so R^2 against K e is the
same): normal (F~z vs e_z over presses, two-segment piecewise linear), shear_x / shear_y
(F~x, F~y vs e_x, e_y in the shears, linear), torque (tau~z vs e_rz over twists, linear).
``saturated_frames`` counts the frames in which a bound of the gel model acted
(:mod:`sim.sts.deformation`); inside the calibration range it should be 0.
"""

from __future__ import annotations

import json
import logging
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from backend.workflows.calibration_run import MAX_PRESSES, MAX_SHEAR_SETS, MAX_TWIST_SETS
from sim.configs import ConfigError
from sim.host import HostWatch, describe

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class SensorBenchConfig:
    """Options of ``sts-studio bench sensor``."""

    presses: int = field(default=2, metadata={"help": "calibration presses"})
    shear_sets: int = field(default=1, metadata={"help": "calibration shear sets (x and y)"})
    twist_sets: int = field(default=1, metadata={"help": "calibration twist sets"})
    settle_steps: int = field(default=3, metadata={"help": "control periods to settle per step"})
    visual_frames: int = field(default=60, metadata={"help": "visual-mode frames timed"})
    seed: int = 0
    json: bool = field(default=False, metadata={"help": "print one JSON object as the last line"})

    def __post_init__(self) -> None:
        for name, top in (
            ("presses", MAX_PRESSES),
            ("shear_sets", MAX_SHEAR_SETS),
            ("twist_sets", MAX_TWIST_SETS),
            ("settle_steps", 20),
            ("visual_frames", 10_000),
        ):
            value = getattr(self, name)
            if not 1 <= value <= top:
                raise ConfigError(f"--{name.replace('_', '-')} must be 1 to {top}, got {value}")


class _Timed:
    """Times every call of one bound method into ``into`` (ms), keyed by ``key(args)``."""

    def __init__(self, fn, into: dict[str, list[float]], key, after=None) -> None:
        self.fn, self.into, self.key, self.after = fn, into, key, after

    def __call__(self, *args: Any) -> Any:
        t0 = time.perf_counter()
        out = self.fn(*args)
        self.into[self.key(args)].append((time.perf_counter() - t0) * 1e3)
        if self.after is not None:
            self.after(args)
        return out


def _measure(cfg: SensorBenchConfig) -> dict:
    from backend.workflows.calibration_run import CalibrationRunConfig, calibration_program
    from backend.workflows.headless import HeadlessRig

    t_start = time.perf_counter()
    rig = HeadlessRig(store=None)
    try:
        twin = rig.backend.twin  # type: ignore[attr-defined]
        sensor = twin.sts
        times: dict[str, list[float]] = {"tactile": [], "visual": [], "processing": []}
        tactile_frame: list[float] = []  # render + processing of each processed frame
        saturated = [0]

        def count_saturated(args) -> None:
            saturated[0] += bool(sensor.ground_truth().get("saturated"))

        # the instance attributes shadow the methods for this benchmark's rig only
        sensor.render = _Timed(sensor.render, times, lambda a: a[1], count_saturated)
        processor: Any = rig.core.tactile.processor
        processor.process = _Timed(
            processor.process,
            times,
            lambda a: "processing",
            lambda a: (
                tactile_frame.append(times["tactile"][-1] + times["processing"][-1])
                if times["tactile"]
                else None
            ),
        )
        run = rig.run(
            calibration_program,
            CalibrationRunConfig(
                seed=cfg.seed,
                presses=cfg.presses,
                shear_sets=cfg.shear_sets,
                twist_sets=cfg.twist_sets,
                settle_steps=cfg.settle_steps,
            ),
        )
        for _ in range(cfg.visual_frames):
            sensor.render(twin.data, "visual")
        view = sensor.view
        renders = (view.renders, view.reused, list(view.render_ms)) if view else (0, 0, [])
        # a moving finger's visual frame: the scene is rendered afresh every time (the
        # class's method: the timed wrapper above counts the still frames only)
        times["visual_moving"] = []
        for _ in range(cfg.visual_frames):
            if view is not None:
                view.invalidate()
            t0 = time.perf_counter()
            type(sensor).render(sensor, twin.data, "visual")
            times["visual_moving"].append((time.perf_counter() - t0) * 1e3)
    finally:
        rig.close()
    assert run.calibration is not None
    fits = run.calibration.fits
    med = {k: float(np.median(v)) if v else float("nan") for k, v in times.items()}
    names = {"normal": "z", "shear_x": "x", "shear_y": "y", "torque": "tz"}
    return {
        "visual_ms": med["visual"],
        "tactile_ms": med["tactile"],
        "processing_ms": med["processing"],
        "total_ms": med["visual"] + med["tactile"] + med["processing"],
        # one frame as the rig meets it: a tactile frame rendered and processed, and a
        # visual frame while the finger moves (no scene to reuse; visual_ms is a still one)
        "tactile_frame_ms": float(np.median(tactile_frame)) if tactile_frame else float("nan"),
        "visual_moving_ms": med["visual_moving"],
        "r2": {k: float(fits[a].r2) for k, a in names.items()},
        "normal_knee_m": fits["z"].knee,
        "samples": {k: int(fits[a].n) for k, a in names.items()},
        # normal samples beyond the calibrated range, where the reading had saturated
        "normal_saturated": int(fits["z"].n_saturated),
        "normal_data_max_m": fits["z"].e_data_max,
        "ranges": {
            "normal_e_m": [fits["z"].e_min, fits["z"].e_max],
            "shear_x_e_m": [fits["x"].e_min, fits["x"].e_max],
            "shear_y_e_m": [fits["y"].e_min, fits["y"].e_max],
            "torque_e_rad": [fits["tz"].e_min, fits["tz"].e_max],
        },
        "frames": {k: len(v) for k, v in times.items()},
        "saturated_frames": saturated[0],
        # GL renders of the sensor camera done / skipped because nothing had moved
        "scene_renders": renders[0],
        "scene_reused": renders[1],
        "scene_render_ms": float(np.median(renders[2])) if renders[2] else float("nan"),
        "motions": "calibration run (presses, shears, twists against the locked glass knob)",
        "wall_s": time.perf_counter() - t_start,
    }


def _table(result: dict) -> str:
    lines = ["simulated STS sensor (212 x 120), medians per frame on this machine", ""]
    lines.append(f"{'figure':<16}{'value':>10}  target")
    lines.append(f"{'visual_ms':<16}{result['visual_ms']:>10.2f}")
    lines.append(f"{'tactile_ms':<16}{result['tactile_ms']:>10.2f}")
    lines.append(f"{'processing_ms':<16}{result['processing_ms']:>10.2f}")
    lines.append(
        f"{'total_ms':<16}{result['total_ms']:>10.2f}  <= 5 (visual + tactile + processing)"
    )
    lines.append(
        f"{'tactile_frame':<16}{result['tactile_frame_ms']:>10.2f}  one tactile frame, "
        "rendered and processed"
    )
    lines.append(
        f"{'visual_moving':<16}{result['visual_moving_ms']:>10.2f}  one visual frame of a "
        "moving finger (visual_ms: a still one, its scene reused)"
    )
    lines.append(
        f"{'scene_render_ms':<16}{result['scene_render_ms']:>10.2f}  one GL render of the "
        f"sensor camera (a blurred faint scene's at its lower resolution); "
        f"{result['scene_renders']} done, {result['scene_reused']} skipped (nothing had moved)"
    )
    for k, target in (
        ("normal", ">= 0.97"),
        ("shear_x", ">= 0.97"),
        ("shear_y", ">= 0.97"),
        ("torque", ""),
    ):
        lines.append(f"{'r2.' + k:<16}{result['r2'][k]:>10.4f}  {target}")
    if result.get("normal_saturated"):
        lines.append(
            f"{'normal_cut':<16}{result['normal_saturated']:>10}  normal samples read flat "
            f"beyond {1e3 * result['ranges']['normal_e_m'][1]:.1f} mm (pressed to "
            f"{1e3 * result['normal_data_max_m']:.1f} mm): the calibrated range ends there"
        )
    lines.append(
        f"{'saturated':<16}{result['saturated_frames']:>10}  frames where the gel model hit a bound"
    )
    lines.append("")
    lines.append(describe(result["machine"]))
    lines.append(f"motions: {result['motions']}")
    lines.append(f"samples {result['samples']}, e ranges {result['ranges']}")
    return "\n".join(lines)


def run(cfg: SensorBenchConfig) -> int:
    with HostWatch() as host:
        result = _measure(cfg)
    result["machine"] = host.facts()
    print(_table(result))
    if cfg.json:
        print(json.dumps(result, sort_keys=True))
    return 0
