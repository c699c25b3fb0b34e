"""The studio's rows of the ``sts-studio`` command table (keep it a plain list)."""

from __future__ import annotations

from sim.configs import Command

COMMANDS = [
    Command(
        name="serve",
        config="studio.serve:ServeConfig",
        run="studio.serve:run",
        help="start the rig, the HTTP API (127.0.0.1:8000) and the browser UI (port 8080)",
        twin=True,
    ),
    Command(
        name="bench ui",
        config="studio.ui.bench:BenchUiConfig",
        run="studio.ui.bench:run",
        help="server-side update time per tick of the browser UI, with browsers watching",
    ),
]
