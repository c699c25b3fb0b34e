"""The backend's rows of the ``sts-studio`` command table (keep it a plain list)."""

from __future__ import annotations

from studio.commandtable import Command

COMMANDS = [
    Command(
        name="bench store",
        config="backend.store.bench:BenchStoreConfig",
        run="backend.store.bench:run",
        help="time recording a step and reading an episode in the SQLite store",
    ),
]
