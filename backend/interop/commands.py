"""The interop rows of the ``sts-studio`` command table (keep it a plain list)."""

from __future__ import annotations

from sim.configs import Command

COMMANDS = [
    Command(
        name="export",
        config="backend.interop.cli:ExportConfig",
        run="backend.interop.cli:run_export",
        help="export a dataset as LeRobotDataset v3.0 (--format lerobot) or robomimic hdf5",
    ),
    Command(
        name="import",
        config="backend.interop.cli:ImportConfig",
        run="backend.interop.cli:run_import",
        help="import a tactile-il folder or a studio LeRobot v3.0 export as a new dataset",
    ),
]
