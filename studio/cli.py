"""The ``sts-studio`` command line.

Subcommands are declared in each package's light-weight ``commands`` module
(``sim.commands``, ``backend.sts.commands``, ``backend.commands``,
``models.commands``, ``studio.commands``) as :class:`Command` rows; the module that does the work
is imported only when its command runs, so ``sts-studio --help`` is fast.
"""

from __future__ import annotations

import argparse
import importlib
import itertools
import logging
import os
import sys
import typing
from collections.abc import Sequence

from backend.store.errors import StoreError
from sim.configs import Command, ConfigError
from sim.render_env import apply_render_defaults
from studio.cli_options import add_config_arguments, config_from_namespace

COMMAND_MODULES = (
    "sim.commands",
    "backend.sts.commands",
    "backend.commands",
    "backend.interop.commands",
    "models.commands",
    "studio.commands",
)


def all_commands() -> list[Command]:
    rows: list[Command] = []
    for name in COMMAND_MODULES:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name is None or not name.startswith(exc.name):
                raise  # a real import error inside an existing command table
            continue
        rows.extend(module.COMMANDS)
    return sorted(rows, key=lambda c: c.name)


def _usage(commands: list[Command]) -> str:
    width = max(len(c.name) for c in commands) if commands else 10
    lines = [
        "usage: sts-studio COMMAND [options]   (sts-studio COMMAND --help for its options)",
        "",
    ]
    lines.append("commands:")
    lines += [f"  {c.name.ljust(width)}  {c.help}" for c in commands]
    return "\n".join(lines)


def _did_you_mean(args: list[str], commands: list[Command]) -> str:
    """``"; did you mean 'train'?"`` for a mistyped command, else ``""``."""
    import difflib

    names = [c.name for c in commands]
    for n in (2, 1):  # "bench sensr" -> "bench sensor", "trian" -> "train"
        typed = " ".join(args[:n])
        close = difflib.get_close_matches(typed, names, n=3, cutoff=0.75)
        if close:
            return "; did you mean " + " or ".join(repr(c) for c in close) + "?"
    return ""


def _resolve(spec: str) -> typing.Any:
    module, _, attr = spec.partition(":")
    return getattr(importlib.import_module(module), attr)


#: argparse dest of ``--sts-optics`` (no config has a field of this name)
STS_OPTICS_DEST = "_sts_optics"


def _sts_optics_name(name: str) -> str:
    """argparse type of ``--sts-optics``: the name, or an error listing the valid ones."""
    from sim.sts.config import check_sts_optics

    try:
        return check_sts_optics(name)
    except ConfigError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _set_sts_optics(name: str | None) -> None:
    """Make ``name`` the STS optics preset of every twin this process (and the jobs it
    starts) builds without naming one; None leaves it as it is."""
    if name is None:
        return
    from sim.sts.config import STS_OPTICS_ENV, check_sts_optics

    os.environ[STS_OPTICS_ENV] = check_sts_optics(name)


def option_names(parser: argparse.ArgumentParser) -> dict[str, str]:
    """argparse dest (a config field) -> how the command line spells it (``--steps``,
    ``DATASET``), to name the fields of a ConfigError's problems."""
    names = {}
    for action in parser._actions:  # argparse has no public list of its actions
        long = [o for o in action.option_strings if o.startswith("--")]
        spelled = long[0] if long else action.metavar
        if isinstance(spelled, str):
            names[action.dest] = spelled
    return names


def main(argv: Sequence[str] | None = None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    apply_render_defaults()  # before anything makes a GL context
    logging.basicConfig(
        level=os.environ.get("STS_STUDIO_LOG", "INFO").upper(),
        format="%(asctime)s %(levelname)s %(name)s: %(message)s",
        stream=sys.stderr,
    )
    commands = all_commands()
    by_words = {tuple(c.name.split()): c for c in commands}
    chosen: Command | None = None
    for n in range(min(3, len(args)), 0, -1):
        if tuple(args[:n]) in by_words:
            chosen = by_words[tuple(args[:n])]
            args = args[n:]
            break
    if chosen is None:
        if not args or args[0] in ("-h", "--help", "help"):
            print(_usage(commands))
            return 0
        words = list(itertools.takewhile(lambda a: not a.startswith("-"), args[:2])) or args[:1]
        group = [c for c in commands if c.name.startswith(args[0] + " ")]
        if group and args[1:2] in (["-h"], ["--help"]):  # "sts-studio bench --help"
            print(_usage(group))
            return 0
        if group and len(words) < 2:  # "sts-studio bench": which bench?
            print(
                f"sts-studio: {args[0]!r} needs one of: "
                + ", ".join(c.name.split(" ", 1)[1] for c in group)
                + f"  (e.g. sts-studio {group[0].name} --help)\n",
                file=sys.stderr,
            )
            print(_usage(group), file=sys.stderr)
            return 2
        print(
            f"sts-studio: unknown command {' '.join(words)!r}{_did_you_mean(words, commands)}\n",
            file=sys.stderr,
        )
        print(_usage(group or commands), file=sys.stderr)
        return 2
    config_cls = _resolve(chosen.config)
    parser = argparse.ArgumentParser(prog=f"sts-studio {chosen.name}", description=chosen.help)
    add_config_arguments(parser, config_cls)
    if chosen.twin:
        parser.add_argument(
            "--sts-optics",
            dest=STS_OPTICS_DEST,
            metavar="NAME",
            type=_sts_optics_name,
            default=None,
            help="the twin's STS optics preset: real-matched (the real sensor's dot grid, "
            "moving as in real STS footage; see sim.sts.config.StsSimConfig.matched_to_real) "
            "or narrow (the twin's optics until session 11: 200 dots seen by a 36 deg "
            "camera, moving about 3x too far); also for the jobs it starts "
            "(default: $STS_STUDIO_STS_OPTICS, else real-matched)",
        )
    ns = parser.parse_args(args)
    try:
        if chosen.twin:
            _set_sts_optics(getattr(ns, STS_OPTICS_DEST))
        config = config_from_namespace(config_cls, ns)
        result = _resolve(chosen.run)(config)
    except ConfigError as exc:
        parser.exit(2, f"sts-studio {chosen.name}: error: {exc.naming(option_names(parser))}\n")
    except KeyboardInterrupt:
        return 130
    except StoreError as exc:  # the store's state, not the command line: a full disk, a
        # store from a newer studio, one locked for too long; the message says what to do
        print(f"sts-studio {chosen.name}: {exc}", file=sys.stderr)
        return 1
    return int(result or 0)


if __name__ == "__main__":
    raise SystemExit(main())
