"""A fake of the part of pyserial (``serial``) that the STS LED switch uses, with an LED
controller behind a port name.

``serial.Serial(port, baudrate=..., timeout=...)``, ``write(bytes)``, ``flush()``,
``readline() -> bytes`` (b"" on timeout), ``close()``, ``SerialException``. The
controller (:class:`FakeLedController`, one per port in :data:`PORTS`) takes one command
per line: its ``visual`` / ``tactile`` commands switch the LEDs, ``?`` is answered with
``STS-LED mode=<mode>``; anything else is answered with ``ERR``. Select it with
``led.module = "tests.fakes.fake_serial"`` in a rig file.
"""

from __future__ import annotations


class SerialException(OSError):
    """pyserial's error for a port that cannot be opened or used."""


class FakeLedController:
    def __init__(self, visual: str = "V", tactile: str = "T") -> None:
        self.commands = {visual: "visual", tactile: "tactile"}
        self.mode = "off"
        self.received: list[str] = []
        self.replies: list[bytes] = []
        self.answers = True  # False: a controller that hangs (never replies)

    def line(self, text: str) -> None:
        self.received.append(text)
        if text in self.commands:
            self.mode = self.commands[text]
        elif text == "?" and self.answers:
            self.replies.append(f"STS-LED mode={self.mode}\n".encode())
        elif self.answers:
            self.replies.append(b"ERR\n")


#: LED controllers by port name
PORTS: dict[str, FakeLedController] = {}


class Serial:
    def __init__(self, port: str | None = None, baudrate: int = 9600, timeout: float | None = None):
        if port not in PORTS:
            raise SerialException(
                f"[Errno 2] could not open port {port}: No such file or directory"
            )
        self.port, self.baudrate, self.timeout = port, baudrate, timeout
        self._device: FakeLedController | None = PORTS[port]
        self._pending = b""

    @property
    def is_open(self) -> bool:
        return self._device is not None

    def _dev(self) -> FakeLedController:
        if self._device is None:
            raise SerialException("Attempting to use a port that is not open")
        return self._device

    def write(self, data: bytes) -> int:
        dev = self._dev()
        self._pending += bytes(data)
        while b"\n" in self._pending:
            line, self._pending = self._pending.split(b"\n", 1)
            dev.line(line.decode().strip())
        return len(data)

    def flush(self) -> None:
        self._dev()

    def readline(self) -> bytes:
        dev = self._dev()
        return dev.replies.pop(0) if dev.replies else b""

    def close(self) -> None:
        self._device = None
