"""Form checks shared by the panels: inline errors and the validators behind them.

A form's submit callback validates everything first (raising :class:`FormError` with a
message that names what was wrong and what would be valid), shows the message in the
form's :class:`InlineError` and starts nothing; only a clean form reaches the rig or the
job launchers.
"""

from __future__ import annotations

import math
import re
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


def integer_field(gui: Any, label: str, initial: int, minimum: int, maximum: int, **kw: Any):
    """A text field for a whole number (viser's number input rounds and clamps what is
    typed before the server sees it, so a typo would silently become another number);
    read it with :func:`whole_number` and the same bounds. The hint shows the range."""
    return gui.add_text(label, str(initial), hint=f"whole number, {minimum} to {maximum}", **kw)


def task_name(value: Any) -> str:
    """A task in :data:`sim.tasks.TASKS`."""
    if value not in TASKS:
        raise FormError(f"unknown task {value!r}; valid tasks: {', '.join(TASKS)}")
    return str(value)


#: the largest seed a form takes (numpy and the twin take 32-bit seeds)
MAX_SEED = 2**31 - 1


def whole_number(name: str, value: Any, minimum: int = 0, maximum: int | None = None) -> int:
    """An integer in ``minimum..maximum``, exactly as typed: a text field's string (or a
    number) that is a whole number written in digits. ``2.5``, ``abc``, ``1e9``, ``inf``
    and out-of-range values are refused with the valid range; nothing is rounded."""
    valid = (
        f"valid: whole numbers {minimum} to {maximum}"
        if maximum is not None
        else (f"valid: whole numbers from {minimum}")
    )
    if isinstance(value, bool):
        raise FormError(f"{name}: {value!r} is not a number; {valid}")
    if isinstance(value, int):
        number = value
    elif isinstance(value, float):
        if not math.isfinite(value) or value != int(value):
            raise FormError(f"{name}: {value!r} is not a whole number; {valid}")
        number = int(value)
    else:
        text = str(value if value is not None else "").strip().replace("_", "")
        if not re.fullmatch(r"[+-]?\d{1,19}", text):
            try:
                float(text)
                what = "is not a whole number written in digits"
            except ValueError:
                what = "is not a number"
            raise FormError(f"{name}: {str(value)!r} {what}; {valid}")
        number = int(text)
    if number < minimum or (maximum is not None and number > maximum):
        side = f"below {minimum}" if number < minimum else f"above {maximum}"
        raise FormError(f"{name}: {number} is {side}; {valid}")
    return number


def number_list(
    name: str, text: str, minimum: int = 0, maximum: int = MAX_SEED, most: int = 20
) -> list[int]:
    """``"0, 1, 2"`` -> [0, 1, 2]; one to ``most`` whole numbers in ``minimum..maximum``."""
    parts = [p.strip() for p in str(text).replace(";", ",").split(",") if p.strip()]
    if not parts:
        raise FormError(f"{name}: give at least one whole number, e.g. 0 or 0,1,2")
    if len(parts) > most:
        raise FormError(f"{name}: {len(parts)} values; give at most {most}")
    return [whole_number(name, part, minimum, maximum) for part in parts]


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
