"""Form checks shared by the panels: inline errors and the validators behind them.

A form's submit callback validates everything first (raising :class:`FormError` with a
message that names what was wrong and what would be valid), shows the message in the
form's :class:`InlineError` and starts nothing; only a clean form reaches the rig or the
job launchers.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any

from sim.tasks import TASKS


class FormError(ValueError):
    """Bad input in a form; the message is shown inline under the form."""


class InlineError:
    """A markdown line under a form: empty when the form is fine, red text otherwise."""

    def __init__(self, gui: Any, order: float | None = None) -> None:
        self.handle = gui.add_markdown("", order=order)
        self.message = ""

    def show(self, message: str) -> None:
        self.message = message
        self.handle.content = f"<span style='color:#d33'>&#9888; {message}</span>"

    def clear(self) -> None:
        if self.message:
            self.message = ""
            self.handle.content = ""


def task_name(value: Any) -> str:
    """A task in :data:`sim.tasks.TASKS`."""
    if value not in TASKS:
        raise FormError(f"unknown task {value!r}; valid tasks: {', '.join(TASKS)}")
    return str(value)


def whole_number(name: str, value: Any, minimum: int = 0) -> int:
    """An integer >= ``minimum`` (viser number inputs deliver floats)."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise FormError(f"{name}: {value!r} is not a number") from None
    if not math.isfinite(number) or number != int(number):
        raise FormError(f"{name}: {value!r} is not a whole number")
    if number < minimum:
        raise FormError(f"{name}: {int(number)} is below {minimum}; give {minimum} or more")
    return int(number)


def number_list(name: str, text: str, minimum: int = 0) -> list[int]:
    """``"0, 1, 2"`` -> [0, 1, 2]; at least one, each a whole number >= ``minimum``."""
    parts = [p.strip() for p in str(text).replace(";", ",").split(",") if p.strip()]
    if not parts:
        raise FormError(f"{name}: give at least one whole number, e.g. 0 or 0,1,2")
    values = []
    for part in parts:
        try:
            values.append(whole_number(name, int(part), minimum))
        except ValueError:
            raise FormError(f"{name}: {part!r} is not a whole number >= {minimum}") from None
    return values


def choice(name: str, value: Any, valid: Iterable[str]) -> str:
    valid = list(valid)
    if value not in valid:
        raise FormError(f"{name}: {value!r} is not valid; valid: {', '.join(valid) or 'none'}")
    return str(value)


def option_id(name: str, value: Any, empty_hint: str) -> int:
    """The id at the start of a dropdown option like ``"#12 FlatHandleOpen ..."``."""
    text = str(value or "").strip()
    if not text.startswith("#"):
        raise FormError(f"{name}: {empty_hint}")
    try:
        return int(text[1:].split()[0])
    except (ValueError, IndexError):
        raise FormError(f"{name}: {value!r} does not name an id") from None
