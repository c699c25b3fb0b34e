"""The STS LED switch: LEDs off for the visual mode, on for the tactile mode.

One small interface, :class:`LedSwitch` (``open``, ``set_mode``, ``probe``, ``close``),
and two implementations:

- :class:`ManualLedSwitch` for a sensor whose LEDs someone switches by hand (or that
  stays in one mode): it only remembers and logs the mode the studio asked for;
- :class:`SerialLedSwitch` for a microcontroller on a serial port that takes one
  command per mode (``led.visual`` / ``led.tactile`` in the rig file). pyserial is
  imported only when the port is opened (it is not a dependency of the studio).

:func:`make_led_switch` builds the one a :class:`~backend.rig.rigfile.LedSpec` names.
"""

from __future__ import annotations

import importlib
import logging
import time
from abc import ABC, abstractmethod
from collections.abc import Callable
from typing import Any

from backend.rig.errors import LedError
from backend.rig.rigfile import LedSpec
from sim.contract import STS_MODES

log = logging.getLogger(__name__)

SERIAL_HINT = (
    "pyserial is not installed: .venv/bin/pip install pyserial (or use led.kind = 'manual')"
)


class LedSwitch(ABC):
    """Switches the STS between visual (LEDs off) and tactile (LEDs on)."""

    mode: str | None = None

    def open(self) -> LedSwitch:
        return self

    def close(self) -> None:
        return None

    @abstractmethod
    def set_mode(self, mode: str) -> None:
        """``visual`` or ``tactile``; raises LedError when the switch fails."""

    @abstractmethod
    def probe(self) -> str:
        """Check that the switch answers; returns what it said (raises LedError)."""


class ManualLedSwitch(LedSwitch):
    """LEDs switched by hand: remembers the mode, changes nothing."""

    def set_mode(self, mode: str) -> None:
        if mode != self.mode:
            log.info("STS mode %s: switch the LEDs by hand (led.kind = 'manual')", mode)
        self.mode = mode

    def probe(self) -> str:
        return "manual switch: nothing to ask (the operator switches the LEDs)"


class SerialLedSwitch(LedSwitch):
    """A serial-port LED controller (see the module docstring)."""

    def __init__(self, spec: LedSpec) -> None:
        self.spec = spec
        self._port: Any = None

    def open(self) -> SerialLedSwitch:
        try:
            serial = importlib.import_module(self.spec.module)
        except ModuleNotFoundError as exc:
            if exc.name is not None and self.spec.module.startswith(exc.name):
                raise LedError(SERIAL_HINT) from exc
            raise
        try:
            self._port = serial.Serial(
                self.spec.port, baudrate=self.spec.baud, timeout=self.spec.timeout_s
            )
        except Exception as exc:  # pyserial's SerialException, OSError
            raise LedError(f"cannot open the LED switch on {self.spec.port}: {exc}") from exc
        if self.spec.open_delay_s > 0:
            time.sleep(self.spec.open_delay_s)  # the board may reset when its port opens
        return self

    def close(self) -> None:
        if self._port is not None:
            try:
                self._port.close()
            finally:
                self._port = None

    def _write(self, text: str) -> None:
        if self._port is None:
            raise LedError("the LED switch is not open; call open() first")
        try:
            self._port.write(text.encode())
            self._port.flush()
        except Exception as exc:
            raise LedError(f"writing to the LED switch on {self.spec.port} failed: {exc}") from exc

    def set_mode(self, mode: str) -> None:
        if mode not in STS_MODES:
            raise LedError(f"STS mode {mode!r} is not valid; valid: {', '.join(STS_MODES)}")
        self._write(self.spec.visual if mode == "visual" else self.spec.tactile)
        self.mode = mode

    def probe(self) -> str:
        if not self.spec.query:
            return f"port {self.spec.port} open (no led.query configured to ask it)"
        self._write(self.spec.query)
        end = time.monotonic() + self.spec.timeout_s
        while time.monotonic() < end:
            line = self._port.readline().decode(errors="replace").strip()
            if line and self.spec.reply in line:
                return line
        expected = f"a line containing {self.spec.reply!r}" if self.spec.reply else "a line"
        raise LedError(
            f"the LED switch on {self.spec.port} did not answer {self.spec.query!r} with "
            f"{expected} within {self.spec.timeout_s} s"
        )


#: ``led.kind`` -> factory(spec)
LED_SWITCHES: dict[str, Callable[[LedSpec], LedSwitch]] = {
    "manual": lambda spec: ManualLedSwitch(),
    "serial": SerialLedSwitch,
}


def make_led_switch(spec: LedSpec) -> LedSwitch:
    """The switch ``spec.kind`` names (not opened yet)."""
    return LED_SWITCHES[spec.kind](spec)
