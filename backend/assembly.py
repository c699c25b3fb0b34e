"""The studio's assembly: what one ``sts-studio serve`` process shares.

:class:`Studio` owns the episode store (opened under the data folder; opening marks
episodes left recording by a dead process aborted), the :class:`~backend.rig.rig.Rig`,
the job launchers ``POST /jobs`` offers and the rig programs ``POST /rig/programs/{name}``
offers (:class:`ProgramSpec`). Extra services (the viser UI) are objects with
``start()``/``stop()`` (:class:`Service`) that get the studio, start after the rig and
stop before it.

Serving it over HTTP is :mod:`backend.server`'s job. The API (:mod:`backend.api`), the
server and the UI import this module; it imports only :mod:`backend.rig` and
:mod:`backend.store`, so that none of them forms a loop with it.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

from backend import store as st
from backend.rig.backends import make_robot
from backend.rig.programs import ProgramFn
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
    program takes none). help: one line for ``GET /rig/programs``. check: ``check(store,
    request)`` before anything starts, for what only the store knows (a model id): it
    raises ``store.NotFound`` (404) or ``store.InvalidValue`` (422) with a message."""

    fn: ProgramFn
    params: type | None = None
    help: str = ""
    check: Callable[[Any, Any], None] | None = None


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
