"""Settings of the HTTP API: where it binds and the access token."""

from __future__ import annotations

import ipaddress
from dataclasses import dataclass


def is_loopback(host: str) -> bool:
    """True for 127.0.0.0/8, ::1 and ``localhost``; False for 0.0.0.0 and other hosts."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


class InsecureBind(ValueError):
    """Binding off loopback was asked for without an access token."""


@dataclass(frozen=True)
class ApiSettings:
    """host/port: where uvicorn binds (default loopback only). token: the access token
    every request must carry (``Authorization: Bearer <token>``, or ``?token=`` on the
    WebSocket); required when ``host`` is not loopback. stream_hz: most snapshots per
    second one WebSocket client gets."""

    host: str = "127.0.0.1"
    port: int = 8000
    token: str | None = None
    stream_hz: float = 10.0

    def __post_init__(self) -> None:
        if not 0 <= self.port <= 65535:
            raise ValueError(f"port {self.port} is not in 0..65535")
        if self.token and len(self.token) < 8:
            raise ValueError("the access token must have at least 8 characters")
        if not is_loopback(self.host) and not self.token:
            raise InsecureBind(
                f"refusing to bind {self.host}: off loopback the API needs an access token "
                "(--token, or STS_STUDIO_TOKEN); or bind 127.0.0.1"
            )
        if not 0 < self.stream_hz <= 60:
            raise ValueError(f"stream_hz {self.stream_hz} is not in (0, 60]")
