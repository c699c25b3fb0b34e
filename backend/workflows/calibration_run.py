"""The autonomous calibration run (DESIGN.md section 6).

Against a fixed calibration object (the glass knob, its door locked on the twin), from
a start 1-3 mm short of contact: normal presses in 1 mm steps of commanded travel to
25-35 mm; after a press, shears of 10 mm in 1 mm steps each way in x and y; twists in
1 degree steps to 12 degrees each way. Each step waits ``settle_steps`` control periods
and records (e, F~) with e = desired - measured pose in the sensor (tool) frame. The
motion is undone between trajectories. Then every axis is fitted
(:mod:`backend.workflows.calibration_fit`) and plotted.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np

from backend.workflows.calibration_fit import Calibration, fit_calibration
from backend.workflows.headless import wrench4
from backend.workflows.plots import scatter_fit_png
from sim.configs import ConfigError
from sim.transforms import compose_tool_delta, tool_delta_between

log = logging.getLogger(__name__)


#: upper bounds of the run's counts (a run of the most takes a few minutes on the twin)
MAX_PRESSES, MAX_SHEAR_SETS, MAX_TWIST_SETS = 20, 10, 10


@dataclass(frozen=True)
class CalibrationRunConfig:
    """Distances in m, angles in rad."""

    seed: int = 0
    presses: int = 3
    press_travel: tuple[float, float] = (0.025, 0.035)
    press_step: float = 0.001
    shear_sets: int = 2
    shear_depth: float = (
        0.015  # commanded press before shearing: K e = 11 N keeps a 10 mm shear stuck
    )
    shear_travel: float = 0.010
    shear_step: float = 0.001
    twist_sets: int = 2
    twist_max: float = float(np.radians(12))
    twist_step: float = float(np.radians(1))
    settle_steps: int = 3
    matched_axes: tuple[str, ...] = ("z",)

    def __post_init__(self) -> None:
        if min(self.presses, self.shear_sets, self.twist_sets) < 1:
            raise ConfigError("presses, shear_sets and twist_sets must each be at least 1")
        for name, top in (
            ("presses", MAX_PRESSES),
            ("shear_sets", MAX_SHEAR_SETS),
            ("twist_sets", MAX_TWIST_SETS),
        ):
            if getattr(self, name) > top:
                raise ConfigError(
                    f"{name}: {getattr(self, name)} is above {top}; valid: 1 to {top}"
                )
        if self.settle_steps < 1:
            raise ConfigError("settle_steps must be at least 1")


@dataclass
class CalibrationRun:
    samples: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)
    calibration: Calibration | None = None
    plots: dict[str, bytes] = field(default_factory=dict)

    def report(self) -> dict:
        if self.calibration is None:
            return {}
        return {
            axis: {
                "r2": round(f.r2, 5),
                "kind": f.kind,
                "slope": f.slope,
                "knee": f.knee,
                "slope2": f.slope2,
                "e_range": [f.e_min, f.e_max],
                "f_range": [f.f_min, f.f_max],
                "n": f.n,
                # samples beyond e_range where the reading had saturated (fit_piecewise)
                "saturated": f.n_saturated,
            }
            for axis, f in self.calibration.fits.items()
        }


def _plan_size(cfg: CalibrationRunConfig) -> int:
    press = cfg.presses * round(cfg.press_travel[1] / cfg.press_step)
    shear = cfg.shear_sets * (
        round(cfg.shear_depth / cfg.press_step) + 4 * round(cfg.shear_travel / cfg.shear_step)
    )
    twist = cfg.twist_sets * 2 * round(cfg.twist_max / cfg.twist_step)
    return press + shear + twist


def calibration_program(robot, ctx, cfg: CalibrationRunConfig = CalibrationRunConfig()):
    """Rig program: run the calibration; returns a :class:`CalibrationRun` (fitted, with
    plots). Progress goes to ``ctx.report``. Raises
    :class:`backend.workflows.calibration_fit.CalibrationRefused` when the data is degenerate."""
    rng = np.random.default_rng(cfg.seed)
    data: dict[str, tuple[list[float], list[float]]] = {a: ([], []) for a in ("x", "y", "z", "tz")}
    total = max(1, _plan_size(cfg))
    done = 0

    def hold(pos, quat, axis: str | None, index: int | None, component: int | None):
        nonlocal done
        yield from _ramp_to(robot, ctx, pos, quat)
        for _ in range(cfg.settle_steps):
            yield
        snap = ctx.state
        if axis is not None:
            err = tool_delta_between(snap.tool_pos, snap.tool_quat, pos, quat)
            data[axis][0].append(float(err[component]))
            data[axis][1].append(float(wrench4(snap)[index]))
        done += 1
        ctx.report(min(0.99, done / total), f"calibrating {axis or 'moving'}")

    def start(k: int):
        robot.reset_calibration(int(rng.integers(1 << 30)) + k)
        robot.set_sts_mode("tactile")
        ctx.reset_sts_reference()
        for _ in range(2):  # the untouched frame becomes the tracker's reference
            yield
        return ctx.state

    def lift(s0):
        """Undo the motion: back to the start pose, short of contact."""
        yield from hold(s0.tool_pos, s0.tool_quat, None, None, None)

    k = 0
    for _ in range(cfg.presses):
        s0 = yield from start(k)
        k += 1
        travel = rng.uniform(*cfg.press_travel)
        for d in np.arange(cfg.press_step, travel + 1e-9, cfg.press_step):
            pos, quat = compose_tool_delta(s0.tool_pos, s0.tool_quat, np.array([0, 0, d, 0, 0, 0]))
            yield from hold(pos, quat, "z", 2, 2)
        yield from lift(s0)
    for _ in range(cfg.shear_sets):
        s0 = yield from start(k)
        k += 1
        for comp, axis in ((0, "x"), (1, "y")):
            for sign in (1.0, -1.0):
                # press, shear one way in 1 mm steps, come back, lift off (re-reference)
                for d in np.arange(cfg.press_step, cfg.shear_depth + 1e-9, cfg.press_step):
                    pos, quat = compose_tool_delta(
                        s0.tool_pos, s0.tool_quat, np.array([0, 0, d, 0, 0, 0])
                    )
                    yield from hold(pos, quat, None, None, None)
                for d in np.arange(cfg.shear_step, cfg.shear_travel + 1e-9, cfg.shear_step):
                    delta = np.array([0, 0, cfg.shear_depth, 0, 0, 0], float)
                    delta[comp] = sign * d
                    pos, quat = compose_tool_delta(s0.tool_pos, s0.tool_quat, delta)
                    yield from hold(pos, quat, axis, comp, comp)
                pos, quat = compose_tool_delta(
                    s0.tool_pos, s0.tool_quat, np.array([0, 0, cfg.shear_depth, 0, 0, 0])
                )
                yield from hold(pos, quat, None, None, None)
                yield from lift(s0)
    for _ in range(cfg.twist_sets):
        s0 = yield from start(k)
        k += 1
        for d in np.arange(cfg.press_step, cfg.shear_depth + 1e-9, cfg.press_step):
            pos, quat = compose_tool_delta(s0.tool_pos, s0.tool_quat, np.array([0, 0, d, 0, 0, 0]))
            yield from hold(pos, quat, None, None, None)
        for sign in (1.0, -1.0):
            for a in np.arange(cfg.twist_step, cfg.twist_max + 1e-9, cfg.twist_step):
                pos, quat = compose_tool_delta(
                    s0.tool_pos, s0.tool_quat, np.array([0, 0, cfg.shear_depth, 0, 0, sign * a])
                )
                yield from hold(pos, quat, "tz", 3, 5)
        yield from lift(s0)

    run = CalibrationRun({a: (np.array(e), np.array(f)) for a, (e, f) in data.items()})
    run.calibration = fit_calibration(run.samples, cfg.matched_axes, meta={"seed": cfg.seed})
    units = {
        "x": ("e_x (m)", "F~x (px)"),
        "y": ("e_y (m)", "F~y (px)"),
        "z": ("e_z (m)", "F~z"),
        "tz": ("e_rz (rad)", "tau~z"),
    }
    for axis, fit in run.calibration.fits.items():
        e, f = run.samples[axis]
        run.plots[axis] = scatter_fit_png(
            e,
            f,
            fit.predict,
            title=f"{axis}: R2 {fit.r2:.3f}",
            xlabel=units[axis][0],
            ylabel=units[axis][1],
        )
    ctx.report(1.0, "fitted")
    return run


def _ramp_to(
    robot, ctx, pos: np.ndarray, quat: np.ndarray, max_trans: float = 0.03, max_rot: float = 0.06
):
    """Set the desired pose to (pos, quat) in increments within the rig's per-command caps
    (one control period each, except the last, which the caller waits on)."""
    snap = ctx.state
    delta = tool_delta_between(snap.desired_pos, snap.desired_quat, pos, quat)
    n = int(
        np.ceil(
            max(
                float(np.linalg.norm(delta[:3])) / max_trans,
                float(np.linalg.norm(delta[3:])) / max_rot,
                1.0,
            )
        )
    )
    for i in range(1, n):
        p, q = compose_tool_delta(snap.desired_pos, snap.desired_quat, delta * (i / n))
        robot.set_desired_pose(p, q)
        yield
    robot.set_desired_pose(pos, quat)


def store_calibration(store, run: CalibrationRun, accept: bool) -> int:
    """Store the run as a new calibration version; ``accept`` makes it the active one."""
    from backend import store as st

    assert run.calibration is not None
    cal = st.create_calibration(
        store,
        params=run.calibration.to_dict(),
        fit_report=run.report(),
        plots=run.plots,
        activate=accept,
    )
    return cal.id
