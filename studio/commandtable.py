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
    """

    name: str
    config: str
    run: str
    help: str
