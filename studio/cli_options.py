"""Typed configs turned into command-line options.

Every ``sts-studio`` subcommand takes one dataclass config (declared as in
:mod:`sim.configs`). Its fields become
options (``foo_bar`` -> ``--foo-bar``); field metadata may carry ``help``,
``positional=True``, ``flag`` (the option's name when it is not the field's, e.g.
``flag="fm"`` -> ``--fm`` for ``force_matching``; the argparse dest stays the field's
name) and ``cli=False`` (a field the command line does not offer, e.g. a job-only one). Supported field types: ``int``, ``float``, ``str``,
``bool`` (``--x`` / ``--no-x``), ``pathlib.Path``, ``Literal[...]`` (choices),
``X | None`` of those, and ``tuple[X, ...]`` / ``list[X]`` (one or more
values). A config validates itself in ``__post_init__`` and raises
:class:`ConfigError` with a message that says what would be valid.
"""

from __future__ import annotations

import argparse
import dataclasses
import types
import typing
from pathlib import Path
from typing import Any, Literal, get_args, get_origin

from sim.configs import ConfigError

__all__ = ["ConfigError", "add_config_arguments", "config_from_namespace"]


def _unwrap_optional(tp: Any) -> tuple[Any, bool]:
    origin = get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in get_args(tp) if a is not type(None)]
        if len(args) == 1:
            return args[0], True
    return tp, False


def _scalar_parser(tp: Any) -> tuple[Any, list[Any] | None]:
    """Return (callable converting a string, choices or None)."""
    if get_origin(tp) is Literal:
        choices = list(get_args(tp))
        kind = type(choices[0])
        return kind, choices
    if tp in (int, float, str):
        return tp, None
    if tp is Path:
        return Path, None
    raise TypeError(f"unsupported config field type {tp!r}")


def add_config_arguments(parser: argparse.ArgumentParser, cls: type) -> None:
    """Add one option per field of the dataclass ``cls`` to ``parser``."""
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        if not f.init or f.metadata.get("cli", True) is False:
            continue
        tp, _optional = _unwrap_optional(hints[f.name])
        help_text = f.metadata.get("help", "")
        default = (
            f.default
            if f.default is not dataclasses.MISSING
            else (f.default_factory() if f.default_factory is not dataclasses.MISSING else None)
        )
        required = f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING
        positional = f.metadata.get("positional", False)
        name = f.metadata.get("flag", f.name)
        flag = "--" + name.replace("_", "-")
        if tp is bool:
            parser.add_argument(
                flag,
                dest=f.name,
                action=argparse.BooleanOptionalAction,
                default=default,
                help=help_text,
            )
            continue
        origin = get_origin(tp)
        nargs: str | None = None
        if origin in (tuple, list):
            inner = next(a for a in get_args(tp) if a is not Ellipsis)
            conv, choices = _scalar_parser(inner)
            nargs = "+"
        else:
            conv, choices = _scalar_parser(tp)
        text = " ".join(map(str, default)) if isinstance(default, tuple | list) else default
        shown = f" (default: {text})" if not required and default not in (None, "") else ""
        kwargs: dict[str, Any] = {"type": conv, "help": help_text + shown}
        if name != f.name and not positional:
            kwargs["metavar"] = name.upper()
        if choices is not None:
            kwargs["choices"] = choices
        if nargs:
            kwargs["nargs"] = nargs
        if positional:
            if not required:
                kwargs["nargs"] = "?"
                kwargs["default"] = default
            parser.add_argument(f.name, metavar=name.upper(), **kwargs)
        else:
            parser.add_argument(flag, dest=f.name, default=default, required=required, **kwargs)


def config_from_namespace(cls: type, ns: argparse.Namespace) -> Any:
    """Build the dataclass from parsed options (tuples where the field is a tuple)."""
    hints = typing.get_type_hints(cls)
    values: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        if not f.init or not hasattr(ns, f.name):
            continue
        value = getattr(ns, f.name)
        tp, _ = _unwrap_optional(hints[f.name])
        if get_origin(tp) is tuple and isinstance(value, list):
            value = tuple(value)
        values[f.name] = value
    return cls(**values)
