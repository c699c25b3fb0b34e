"""Exceptions raised by the twin. Messages say what was wrong and what would be valid."""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import ParamSpec, TypeVar

P = ParamSpec("P")
R = TypeVar("R")


class SimError(Exception):
    """Base class of the twin's errors."""


class ActionError(SimError, ValueError):
    """An action or desired pose was refused (non-finite, wrong shape); the arm holds."""


class UnknownTaskError(SimError, KeyError):
    """A task name is not in the registry; the message lists the valid names."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""


class IKError(SimError):
    """No joint configuration reaches the requested pose within the joint limits."""


class TwinFailure(SimError, RuntimeError):
    """The twin or its sensor failed while resetting, stepping or drawing: a state its
    models do not handle or a bug, not bad input. The episode in progress is lost; a
    reset makes the twin usable again. The message names the call and the original error."""


def twin_call(fn: Callable[P, R]) -> Callable[P, R]:
    """Decorate a twin entry point: an unexpected exception inside it is raised as
    :class:`TwinFailure` (chained), the twin's own errors (SimError: refused input,
    unreachable poses) as they are."""

    @functools.wraps(fn)
    def call(*args: P.args, **kwargs: P.kwargs) -> R:
        try:
            return fn(*args, **kwargs)
        except SimError:
            raise
        except Exception as exc:
            raise TwinFailure(f"{fn.__name__} failed: {type(exc).__name__}: {exc}") from exc

    return call
