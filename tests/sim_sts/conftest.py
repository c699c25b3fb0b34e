"""Fixtures of the simulated-STS tests: the twin's arm pressing a fixed knob-like sphere.

One bench (and so one renderer, one GL context) per test session; each test gets it
back at its start pose, out of contact, with a fresh sensor state.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np
import pytest
from contact_bench import ContactBench

from backend.sts.processor import StsProcessor
from sim.sts.config import StsSimConfig
from sim.sts.simulator import StsSimulator


class Press:
    """The bench, a sensor and the backend pipeline, stepped together at 10 Hz."""

    def __init__(self, bench: ContactBench, sensor: StsSimulator):
        self.bench = bench
        self.sensor = sensor
        self.processor = StsProcessor()
        self.reading = None
        self.image = None

    def frames(self, n: int = 1, mode: str = "tactile"):
        for _ in range(n):
            self.bench.step()
            self.image = self.sensor.render(self.bench.data, mode)
            if mode == "tactile":
                self.reading = self.processor.process(self.image)
        return self.reading

    def go(self, offset, steps: int = 1, settle: int = 3, rest: int = 8):
        """Move the carrot to ``offset`` (6,) in ``steps`` steps of ``settle`` frames, then
        let the arm come to rest for ``rest`` more frames (0.1 s each)."""
        start = self.bench.offset.copy()
        end = np.asarray(offset, float)
        for k in range(1, steps + 1):
            self.bench.move_to(start + (end - start) * k / steps)
            self.frames(settle)
        return self.frames(rest)

    def press(self, depth_m: float):
        """Press along tool +z in 1 mm steps from the current offset."""
        target = self.bench.offset.copy()
        target[2] = depth_m
        n = max(1, round(abs(depth_m - self.bench.offset[2]) / 0.001))
        return self.go(target, n)


@pytest.fixture(scope="session")
def sphere_bench() -> ContactBench:
    bench = ContactBench("sphere")
    yield bench
    bench.twin.close()


@pytest.fixture
def press(sphere_bench: ContactBench) -> Press:
    """The sphere bench at rest, a default sensor (shared renderer), a fresh pipeline."""
    from sim.start_pose import Q_SEED

    sphere_bench.twin.reset_to_joints(Q_SEED)
    sphere_bench.move_to(np.zeros(6))
    sensor = StsSimulator(sphere_bench.model, sphere_bench.twin.renderer, StsSimConfig(seed=3))
    p = Press(sphere_bench, sensor)
    p.frames(3)
    return p


@pytest.fixture
def make_sensor(sphere_bench: ContactBench):
    """Build a sensor with config changes on the shared bench and renderer."""
    from sim.start_pose import Q_SEED

    sphere_bench.twin.reset_to_joints(Q_SEED)
    sphere_bench.move_to(np.zeros(6))

    def make(**changes) -> Press:
        cfg = StsSimConfig(**changes)
        return Press(
            sphere_bench, StsSimulator(sphere_bench.model, sphere_bench.twin.renderer, cfg)
        )

    return make
