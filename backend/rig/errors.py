"""The rig's errors: one hierarchy under :class:`RigError`.

Every refusal or failure the rig raises on purpose is a :class:`RigError`, so that a
caller (the HTTP API's status table in :mod:`backend.api.errors`, a script) can tell
"the rig said no" from a bug with one ``except``. Each class also keeps the builtin
base it had before the hierarchy existed (``RuntimeError``, ``ValueError``,
``TimeoutError``), so code that catches those still does. Messages say what was
wrong and what would be valid.

::

    RigError
    ├── RigNotRunning        the rig thread is not running
    ├── RigTimeout           the rig thread did not answer in time
    ├── RigFaulted           motion refused while faulted; recover first
    ├── ProgramBusy          another program owns the arm
    ├── ProgramCancelled     a program was cancelled before it finished
    ├── InputNotTaken        no running program takes this operator input
    ├── LeaseError           the control lease refused (``holder``: who holds it)
    │   ├── LeaseHeld        another client holds it
    │   └── LeaseRequired    nobody holds it; acquire it first
    ├── RecordingError       recording asked for in the wrong state
    ├── SafetyError          a command refused by a safety check
    ├── RobotError           the robot backend refused or failed a command
    │   ├── NotConnectedError
    │   └── NotSupportedError
    ├── CameraError          a camera could not be opened
    ├── LedError             the STS LED switch could not be opened or did not answer
    └── RigFileError         the rig file is missing, unreadable or invalid

This module imports nothing, so every module of :mod:`backend.rig` may import it.
"""

from __future__ import annotations


class RigError(Exception):
    """Base class of everything the rig refuses or fails with on purpose."""


class RigNotRunning(RigError, RuntimeError):
    """The rig thread is not running (not started, stopped, or failed to connect)."""


class RigTimeout(RigError, TimeoutError):
    """The rig thread did not answer in time."""


class RigFaulted(RigError, RuntimeError):
    """Motion was refused because the rig is faulted; recover explicitly first."""


class ProgramBusy(RigError, RuntimeError):
    """Another program owns the arm; cancel it first."""


class ProgramCancelled(RigError, RuntimeError):
    """The program was cancelled before it finished."""


class InputNotTaken(RigError, RuntimeError):
    """No running program takes this operator input (Mode switch, Finish, verdict) (HTTP
    409)."""


class LeaseError(RigError, RuntimeError):
    """A lease operation or a motion command was refused; the message says who holds it."""

    def __init__(self, message: str, holder: str | None) -> None:
        super().__init__(message)
        self.holder = holder


class LeaseHeld(LeaseError):
    """Another client holds the lease (HTTP 423)."""


class LeaseRequired(LeaseError):
    """The caller does not hold the lease and nobody else does either (HTTP 409)."""


class RecordingError(RigError, RuntimeError):
    """Recording was asked for in the wrong state (none open, one already open, no store)."""


class SafetyError(RigError, ValueError):
    """A command was refused by a safety check; the arm holds and nothing changed."""


class RobotError(RigError, RuntimeError):
    """The robot refused or failed a command."""


class NotConnectedError(RobotError):
    """A command was sent to a backend that is not connected (call connect() first)."""


class NotSupportedError(RobotError):
    """This backend cannot do that (e.g. a simulated hand on real hardware)."""


class CameraError(RigError, RuntimeError):
    """A camera could not be opened (the message names it and its source)."""


class LedError(RigError, RuntimeError):
    """The LED switch could not be opened or did not answer."""


class RigFileError(RigError, ValueError):
    """The rig file is missing, unreadable or invalid; the message names the field.

    A ValueError (not studio's ConfigError: the backend does not import the studio);
    ``serve`` and ``rig check`` turn it into an exit status of 2."""
