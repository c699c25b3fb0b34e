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

from collections.abc import Iterable, Mapping
from dataclasses import dataclass


class ConfigError(ValueError):
    """A config value is invalid; the message says what would be valid.

    ``problems``: ``(field, problem)`` pairs, when the error is about named fields of a
    request (e.g. ``("steps", "must be at least 1; ...")``). The message then reads
    ``field problem; field problem``, and each surface may name the fields its own way
    (:meth:`naming`: ``--steps`` on the command line, ``steps`` in a JSON body).
    """

    def __init__(self, message: str = "", problems: Iterable[tuple[str, str]] = ()) -> None:
        self.problems: tuple[tuple[str, str], ...] = tuple(problems)
        super().__init__(message or self.naming({}))

    def naming(self, names: Mapping[str, str]) -> str:
        """The message with each problem's field called ``names[field]`` (default: as is)."""
        if not self.problems:
            return str(self)
        return "; ".join(f"{names.get(f, f)} {p}" for f, p in self.problems)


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
