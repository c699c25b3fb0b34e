"""Command table of the models package (light: nothing heavy is imported here)."""

from __future__ import annotations

from sim.configs import Command

COMMANDS = [
    Command(
        name="train",
        config="models.cli_train:TrainConfig",
        run="models.cli_train:run",
        help="train behaviour-cloning policies on a store dataset (one per seed) and register them",
    ),
    Command(
        name="eval",
        config="models.cli_eval:EvalConfig",
        run="models.cli_eval:run",
        help="roll a trained policy out on the twin (each rollout stored as an episode)",
        twin=True,
    ),
    Command(
        name="bench train",
        config="models.bench:BenchTrainConfig",
        run="models.bench:run",
        help="time training (samples/s, loader share) and inference per profile",
    ),
    Command(
        name="experiment run",
        config="models.experiments.cli:ExperimentRunConfig",
        run="models.experiments.cli:run",
        help="run an experiment grid (train + evaluate per cell) locally or on Ray; resumable",
        twin=True,
    ),
    Command(
        name="experiment report",
        config="models.experiments.cli:ExperimentReportConfig",
        run="models.experiments.cli:report",
        help="an experiment's table, the paper's comparisons and figures",
    ),
]
