"""How every layer declares its configs and its commands, without reaching upward.

Each ``sts-studio`` subcommand takes one typed dataclass config that validates itself in
``__post_init__`` and raises :class:`ConfigError` with a message that says what would be
valid. Each package lists its subcommands as :class:`Command` rows in its light-weight
``commands`` module; :mod:`studio.cli` assembles them and derives the options from the
config (:mod:`studio.cli_options`). Both live here, at the bottom of the dependency
order (``studio -> backend -> sim``, ``models -> backend, sim``), so that the twin, the
backend and the models can use them without importing the studio. Standard library only.
"""

from __future__ import annotations

from dataclasses import dataclass


class ConfigError(ValueError):
    """A config value is invalid; the message says what would be valid."""


@dataclass(frozen=True)
class Command:
    """One subcommand of ``sts-studio``.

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
