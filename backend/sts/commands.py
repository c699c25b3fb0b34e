"""Command table of the STS pipeline (light: nothing heavy is imported here)."""

from __future__ import annotations

from sim.configs import Command

COMMANDS = [
    Command(
        name="sts analyze",
        config="backend.sts.analyze:AnalyzeConfig",
        run="backend.sts.analyze:run",
        help="run the STS pipeline over a recording (video or image folder): markers, F~, contact",
    ),
    Command(
        name="bench sensor",
        config="backend.sts.sensor_bench:SensorBenchConfig",
        run="backend.sts.sensor_bench:run",
        help="simulated STS: visual/tactile/processing ms per frame and F~ vs K e R^2",
    ),
]
