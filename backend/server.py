"""The studio process: store + rig thread + HTTP API (+ extra services such as the UI).

:class:`Studio` owns the pieces one ``sts-studio serve`` process shares: the episode
store (opened under the data folder; opening marks episodes left recording by a dead
process aborted), the :class:`~backend.rig.rig.Rig` and the job launchers the
``POST /jobs`` route offers. Extra services (the viser UI) are objects with
``start()``/``stop()`` that get the studio, start after the rig and stop before it.

:func:`serve` runs uvicorn in the calling thread until Ctrl-C / SIGTERM;
:class:`ServerThread` runs it in a background thread on a free loopback port (tests,
notebooks).
"""

from __future__ import annotations

import logging
import re
import socket
import threading
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

from backend import store as st
from backend.rig.backends import make_robot
from backend.rig.rig import Rig, RigConfig
from backend.rig.robot import RobotBackend

log = logging.getLogger(__name__)


class Service(Protocol):
    """Something started with the studio (e.g. the viser UI on its own port)."""

    def start(self) -> None: ...

    def stop(self) -> None: ...


#: ``launcher(store, config) -> Job``: create the job row and start its process.
JobLauncher = Callable[[st.Store, dict[str, Any]], st.Job]


@dataclass(frozen=True)
class ProgramSpec:
    """A rig program offered over HTTP (``POST /rig/programs/{name}``).

    fn: ``fn(robot, ctx, **params)`` (see :mod:`backend.rig.programs`). params: a
    pydantic model class validating the request body into keyword arguments (None: the
    program takes none). help: one line for ``GET /rig/programs``."""

    fn: Callable[..., Any]
    params: type | None = None
    help: str = ""


@dataclass(frozen=True)
class StudioSettings:
    """data_dir: the one folder the studio writes under. robot: a name in
    :data:`backend.rig.backends.ROBOTS` (``twin``, ``polymetis``)."""

    data_dir: Path
    robot: str = "twin"
    robot_options: Mapping[str, Any] = field(default_factory=dict)
    rig: RigConfig = field(default_factory=RigConfig)


class Studio:
    """See the module docstring. ``robot_factory`` overrides ``settings.robot`` (tests
    pass a hardware fake); ``job_launchers`` maps job kind -> :data:`JobLauncher`;
    ``programs`` maps a name -> :class:`ProgramSpec` (workflows runnable over HTTP)."""

    def __init__(
        self,
        settings: StudioSettings,
        *,
        robot_factory: Callable[[], RobotBackend] | None = None,
        job_launchers: Mapping[str, JobLauncher] | None = None,
        programs: Mapping[str, ProgramSpec] | None = None,
    ) -> None:
        self.settings = settings
        self.data_dir = Path(settings.data_dir).expanduser().resolve()
        self._robot_factory = robot_factory or (
            lambda: make_robot(settings.robot, **dict(settings.robot_options))
        )
        self.job_launchers: dict[str, JobLauncher] = dict(job_launchers or {})
        self.programs: dict[str, ProgramSpec] = dict(programs or {})
        self.services: list[Service] = []
        self.store: st.Store | None = None
        self.rig: Rig | None = None

    def start(self) -> Studio:
        self.data_dir.mkdir(parents=True, exist_ok=True)
        self.store = st.Store.open_in(self.data_dir)
        try:
            self.rig = Rig(self._robot_factory, self.settings.rig, store=self.store).start()
        except BaseException:
            self.store.close()
            raise
        log.info("studio data folder: %s", self.data_dir)
        return self

    def add_service(self, service: Service) -> None:
        """Start ``service`` now; it is stopped (in reverse order) by :meth:`stop`."""
        service.start()
        self.services.append(service)

    def stop(self) -> None:
        for service in reversed(self.services):
            try:
                service.stop()
            except Exception:
                log.exception("stopping service %r failed", service)
        self.services = []
        if self.rig is not None:
            self.rig.stop()
        if self.store is not None:
            self.store.close()

    def __enter__(self) -> Studio:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()


class RedactTokens(logging.Filter):
    """Blank ``token=...`` in log lines (a WebSocket's URL carries the access token)."""

    _pattern = re.compile(r"(token=)[^&\s\"']+")

    def filter(self, record: logging.LogRecord) -> bool:
        message = record.getMessage()
        if "token=" in message:
            record.msg, record.args = self._pattern.sub(r"\1***", message), None
        return True


def _uvicorn_server(app: Any, host: str, port: int, log_level: str) -> Any:
    import uvicorn

    for name in ("uvicorn.access", "uvicorn.error"):
        logger = logging.getLogger(name)
        if not any(isinstance(f, RedactTokens) for f in logger.filters):
            logger.addFilter(RedactTokens())

    config = uvicorn.Config(app, host=host, port=port, log_level=log_level, ws="websockets-sansio")
    return uvicorn.Server(config)


def serve(studio: Studio, api: Any, *, log_level: str = "info") -> None:
    """Serve the API (``api``: :class:`backend.api.settings.ApiSettings`) until interrupted."""
    from backend.api.app import create_app

    app = create_app(studio, api)
    server = _uvicorn_server(app, api.host, api.port, log_level)
    log.info("API on http://%s:%d (docs at /docs)", api.host, api.port)
    server.run()


class ServerThread:
    """uvicorn serving the studio's API in a background thread on a socket bound now
    (``port=0`` picks a free port; :attr:`url`)."""

    def __init__(self, studio: Studio, api: Any, *, log_level: str = "warning") -> None:
        from backend.api.app import create_app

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
