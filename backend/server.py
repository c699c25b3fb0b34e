"""Serving a studio's HTTP API with uvicorn.

:func:`serve` runs uvicorn in the calling thread until Ctrl-C / SIGTERM;
:class:`ServerThread` runs it in a background thread on a socket bound at construction
(``port=0``: a free loopback port; tests, notebooks, ``sts-studio bench rig``). Access
tokens in WebSocket URLs are blanked in uvicorn's log lines (:class:`RedactTokens`).

The studio itself (store, rig, services) is :class:`backend.assembly.Studio`; the app
is :func:`backend.api.app.create_app`.
"""

from __future__ import annotations

import logging
import re
import socket
import threading

import uvicorn
from fastapi import FastAPI

from backend.api.app import create_app
from backend.api.settings import ApiSettings
from backend.assembly import Studio

log = logging.getLogger(__name__)


class RedactTokens(logging.Filter):
    """Blank ``token=...`` in log lines (a WebSocket's URL carries the access token)."""

    _pattern = re.compile(r"(token=)[^&\s\"']+")

    def filter(self, record: logging.LogRecord) -> bool:
        message = record.getMessage()
        if "token=" in message:
            record.msg, record.args = self._pattern.sub(r"\1***", message), None
        return True


def _uvicorn_server(app: FastAPI, host: str, port: int, log_level: str) -> uvicorn.Server:
    for name in ("uvicorn.access", "uvicorn.error"):
        logger = logging.getLogger(name)
        if not any(isinstance(f, RedactTokens) for f in logger.filters):
            logger.addFilter(RedactTokens())

    config = uvicorn.Config(app, host=host, port=port, log_level=log_level, ws="websockets-sansio")
    return uvicorn.Server(config)


def serve(studio: Studio, api: ApiSettings, *, log_level: str = "info") -> None:
    """Serve the API over a started ``studio`` on ``api.host:api.port`` until interrupted."""
    app = create_app(studio, api)
    server = _uvicorn_server(app, api.host, api.port, log_level)
    log.info("API on http://%s:%d (docs at /docs)", api.host, api.port)
    server.run()


class ServerThread:
    """uvicorn serving the studio's API in a background thread on a socket bound now
    (``port=0`` picks a free port; :attr:`url`)."""

    def __init__(self, studio: Studio, api: ApiSettings, *, log_level: str = "warning") -> None:
        # proto IPPROTO_TCP: asyncio sets TCP_NODELAY on accepted connections only for
        # such sockets; without it Nagle + delayed ACKs add ~40 ms to every request
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM, socket.IPPROTO_TCP)
        self._sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self._sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self._sock.bind((api.host, api.port))
        self.port = self._sock.getsockname()[1]
        self.host = api.host
        self.server = _uvicorn_server(create_app(studio, api), api.host, self.port, log_level)
        self._thread = threading.Thread(
            target=self.server.run, kwargs={"sockets": [self._sock]}, daemon=True, name="api"
        )

    @property
    def url(self) -> str:
        host = "127.0.0.1" if self.host in ("0.0.0.0", "") else self.host
        return f"http://{host}:{self.port}"

    def start(self, timeout: float = 20.0) -> ServerThread:
        self._thread.start()
        ready = threading.Event()

        def poll() -> None:
            while not self.server.started and self._thread.is_alive():
                threading.Event().wait(0.02)
            ready.set()

        threading.Thread(target=poll, daemon=True).start()
        if not ready.wait(timeout) or not self.server.started:
            raise RuntimeError(f"the API server did not start on {self.url} within {timeout} s")
        return self

    def stop(self, timeout: float = 10.0) -> None:
        self.server.should_exit = True
        self._thread.join(timeout)
        self._sock.close()

    def __enter__(self) -> ServerThread:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()
