"""Command-line rows of the simulated STS (see studio/cli.py); nothing heavy imported."""

from studio.commandtable import Command

COMMANDS = [
    Command(
        name="bench sensor",
        config="sim.sts.bench:SensorBenchConfig",
        run="sim.sts.bench:run",
        help="simulated STS: visual/tactile/processing ms per frame and F~ vs K e R^2",
    ),
]
