"""Command table of the models package (light: nothing heavy is imported here)."""

from __future__ import annotations

from studio.commandtable import Command

COMMANDS = [
    Command(
        name="train",
        config="models.cli_train:TrainConfig",
        run="models.cli_train:run",
        help="train behaviour-cloning policies on a store dataset (one per seed) and register them",
    ),
    Command(
        name="bench train",
        config="models.bench:BenchTrainConfig",
        run="models.bench:run",
        help="time training (samples/s, loader share) and inference per profile",
    ),
]
