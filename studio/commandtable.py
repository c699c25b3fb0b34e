"""Rows of the ``sts-studio`` command table (no heavy imports here)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Command:
    """One subcommand.

    name: words typed after ``sts-studio`` (e.g. ``"bench sim"``).
    config: ``"module:Class"`` of the dataclass config whose fields become options.
    run: ``"module:function"`` taking that config and returning an exit code (or None).
    help: one line for the command list.
    twin: the command runs the MuJoCo twin (here or in the jobs it starts), so it takes
        ``--sts-optics NAME``, the twin's STS optics preset (sim.sts.config.STS_OPTICS).
    """

    name: str
    config: str
    run: str
    help: str
    twin: bool = False
