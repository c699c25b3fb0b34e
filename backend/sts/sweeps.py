"""Scripted calibration-style sweeps of the simulated STS against a fixed object.

Each sweep moves the impedance-controlled finger (:class:`sim.contact_bench.ContactBench`)
in 1 mm / 1 degree steps, renders and processes a tactile frame every 0.1 s (the
backend pipeline tracks markers frame to frame), and at the end of each settled step
records K e (tool frame, N / Nm), the processed F~ = (Fx px, Fy px, Fz, tau_z px)
and whether the contact was slipping. Between sweeps the finger lifts off in steps,
so the pipeline's dead-band snaps back to its reference.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from backend.sts.processor import StsProcessor
from sim.contact_bench import ContactBench
from sim.sts.simulator import StsSimulator


@dataclass
class SweepLog:
    """Samples of one kind of sweep: K e (S, 6), F~ (S, 4), slipping (S,)."""

    k_e: list[np.ndarray] = field(default_factory=list)
    wrench: list[np.ndarray] = field(default_factory=list)
    slipping: list[bool] = field(default_factory=list)

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return (
            np.array(self.k_e).reshape(-1, 6),
            np.array(self.wrench).reshape(-1, 4),
            np.array(self.slipping, bool),
        )


class SweepRunner:
    """Drives the contact bench and the sensor, timing every render and processing call."""

    def __init__(self, bench: ContactBench, sensor: StsSimulator, processor: StsProcessor):
        self.bench = bench
        self.sensor = sensor
        self.processor = processor
        self.times: dict[str, list[float]] = {"tactile": [], "visual": [], "processing": []}
        self.frames: list[np.ndarray] = []
        self.last = np.zeros(4)
        self.saturated = 0  # frames where a bound of the gel model acted

    def frame(self, mode: str = "tactile") -> None:
        """Advance 0.1 s, render a frame in ``mode`` and (tactile) process it."""
        self.bench.step()
        t0 = time.perf_counter()
        img = self.sensor.render(self.bench.data, mode)
        t1 = time.perf_counter()
        self.times[mode].append((t1 - t0) * 1e3)
        self.saturated += bool(self.sensor.ground_truth().get("saturated"))
        if mode == "tactile":
            reading = self.processor.process(img)
            self.times["processing"].append((time.perf_counter() - t1) * 1e3)
            self.last = reading.wrench.copy()
            if len(self.frames) < 400:
                self.frames.append(img)

    def hold(self, offset: np.ndarray, frames: int) -> None:
        self.bench.move_to(offset)
        for _ in range(frames):
            self.frame()

    def record(self, log: SweepLog) -> None:
        log.k_e.append(self.bench.k_e_tool())
        log.wrench.append(self.last.copy())
        log.slipping.append(bool(self.sensor.ground_truth().get("slipping", False)))

    def path(self, start: np.ndarray, end: np.ndarray, steps: int, settle: int, log=None):
        """Move from ``start`` to ``end`` (tool-frame offsets) in ``steps`` equal steps."""
        for k in range(1, steps + 1):
            self.hold(start + (end - start) * k / steps, settle)
            if log is not None:
                self.record(log)

    def lift(self, from_offset: np.ndarray, settle: int) -> None:
        """Undo a trajectory in 1 mm steps back to the start pose and let the dots rest."""
        n = max(1, int(np.ceil(np.abs(from_offset[:3]).max() / 0.001)))
        self.path(from_offset, np.zeros(6), n, 1)
        for _ in range(settle):
            self.frame()


def axis(i: int, value: float) -> np.ndarray:
    out = np.zeros(6)
    out[i] = value
    return out
