"""Exceptions raised by the twin. Messages say what was wrong and what would be valid."""

from __future__ import annotations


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
