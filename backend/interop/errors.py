"""What can go wrong moving datasets in and out, each with a message that says what was expected.

They are store errors, so the API's one table maps them: a path that is not the format or
a pickle holding more than plain data is 422 (InvalidValue), an existing output is 409.
"""

from __future__ import annotations

from backend.store.errors import Conflict, InvalidValue, NotFound, StoreError


class NotTheFormat(InvalidValue):
    """The folder or file is not of the format named; the message says what that format needs."""

    def __init__(self, path: object, fmt: str, expected: str) -> None:
        super().__init__("path", f"{path} is not a {fmt} dataset: {expected}")
        self.path = path
        self.format = fmt


class UnsafePickle(InvalidValue):
    """A pickle asked for something other than plain data (unpickling can run code)."""

    def __init__(self, path: object, what: str) -> None:
        super().__init__(
            "path",
            f"{path}: refused to unpickle {what}; only plain data is allowed (dict, list, tuple,"
            " str, bytes, numbers, bool, None and numpy arrays/scalars)",
        )
        self.path = path


class OutputExists(Conflict):
    """The output folder or file is already there; exports never overwrite."""

    def __init__(self, path: object) -> None:
        super().__init__(
            f"{path} already exists; choose a new output name (exports never overwrite)"
        )
        self.path = path


class Cancelled(StoreError):
    """The job was asked to stop; what it had written was removed."""


class UnknownDataset(NotFound):
    """No dataset of that name; the message lists those there are."""

    def __init__(self, name: str, known: list[str]) -> None:
        super().__init__("dataset", name)
        self.args = (
            f"dataset {name!r} not found; known datasets: {', '.join(known) if known else 'none yet'}",
        )

    def __str__(self) -> str:
        return str(self.args[0])
