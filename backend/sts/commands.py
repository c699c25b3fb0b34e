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
]
