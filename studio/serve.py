"""``sts-studio serve``: the rig thread, the HTTP API (uvicorn) and the extra services.

Start-up: open the store under ``--data`` (episodes left recording by a killed process
are marked aborted), start the rig (the twin by default), start the extra services
(:data:`SERVICES`, e.g. the viser UI on ``--ui-port``), then serve the API until Ctrl-C
or SIGTERM, and stop everything in reverse order (an episode still recording is
aborted, the arm holds).

What the studio assembles, lists of ``"module:attribute"`` imported at start-up (so that
``backend`` never imports ``studio`` or ``models``):

- :data:`SERVICES`: ``factory(studio: backend.assembly.Studio, config: ServeConfig) ->
  Service`` (an object with ``start()`` and ``stop()``; ``start`` must not block: run
  your server in your own thread). The viser UI goes here; it listens on
  ``config.host:config.ui_port`` and drives the rig in-process (``studio.rig``).
- :data:`JOB_LAUNCHERS`: a ``dict[str, backend.assembly.JobLauncher]`` (job kind ->
  ``launch(store, config) -> Job``) offered by ``POST /jobs``.
- :data:`PROGRAMS`: a ``dict[str, backend.assembly.ProgramSpec]`` (name -> rig program and
  its parameter model) offered by ``POST /rig/programs/{name}``.
"""

from __future__ import annotations

import importlib
import logging
import os
import signal
import threading
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

from sim.configs import ConfigError

if TYPE_CHECKING:  # at run time imported where used, like the other backend imports here
    from backend.assembly import JobLauncher, ProgramSpec, Studio
    from backend.rig.rigfile import RigFile

log = logging.getLogger(__name__)

SERVICES: tuple[str, ...] = ("studio.ui.service:create_service",)
JOB_LAUNCHERS: tuple[str, ...] = (
    "backend.jobs.launchers:JOB_LAUNCHERS",
    "studio.job_checks:JOB_LAUNCHERS",  # the same, configs checked at submission
)
PROGRAMS: tuple[str, ...] = (
    "backend.workflows.programs:PROGRAMS",
    "models.rollout_program:PROGRAMS",  # policy rollouts on the rig
)
_UVICORN_LEVELS = ("critical", "error", "warning", "info", "debug")


@dataclass
class ServeConfig:
    data: Path | None = field(
        default=None,
        metadata={"help": "data folder (default: $STS_STUDIO_DATA or ~/.local/share/sts-studio)"},
    )
    host: str = field(default="127.0.0.1", metadata={"help": "address to bind (API and UI)"})
    port: int = field(default=8000, metadata={"help": "HTTP API port"})
    ui_port: int = field(default=8080, metadata={"help": "browser UI (viser) port"})
    token: str | None = field(
        default=None,
        metadata={"help": "access token (default: $STS_STUDIO_TOKEN); required off loopback"},
    )
    realtime: bool = field(
        default=True,
        metadata={"help": "run the rig at 10 Hz in real time (--no-realtime: as fast as possible)"},
    )
    robot: Literal["twin", "polymetis", "panda"] = field(
        default="twin", metadata={"help": "robot backend (panda needs --rig)"}
    )
    rig: Path | None = field(
        default=None,
        metadata={"help": "rig file of the real Panda (--robot panda; see docs/rig.example.toml)"},
    )
    images: bool = field(default=True, metadata={"help": "render/read camera images"})
    ui: bool = field(default=True, metadata={"help": "start the browser UI"})

    def __post_init__(self) -> None:
        from backend.api.settings import ApiSettings

        if self.token is None:
            self.token = os.environ.get("STS_STUDIO_TOKEN") or None
        for name in ("port", "ui_port"):
            if not 0 <= getattr(self, name) <= 65535:
                raise ConfigError(
                    f"--{name.replace('_', '-')} {getattr(self, name)} is not in 0..65535"
                )
        try:
            self.api = ApiSettings(host=self.host, port=self.port, token=self.token)
        except ValueError as exc:
            raise ConfigError(str(exc)) from None
        self.rig_file = _rig_file(self.robot, self.rig)


def _rig_file(robot: str, path: Path | None) -> RigFile | None:
    """The validated rig file for a real robot (None on the twin); ConfigError otherwise."""
    from backend.rig.errors import RigFileError
    from backend.rig.rigfile import load_rigfile

    if path is None:
        if robot == "panda":
            raise ConfigError("--robot panda needs --rig RIG.toml (see docs/rig.example.toml)")
        return None
    if robot != "panda":
        raise ConfigError(f"--rig is read by --robot panda, not --robot {robot}")
    try:
        return load_rigfile(path)
    except RigFileError as exc:
        raise ConfigError(str(exc)) from None


def _load(spec: str) -> Any:
    """The attribute named by ``"module:attribute"``."""
    module_name, _, attr = spec.partition(":")
    return getattr(importlib.import_module(module_name), attr)


def build_studio(config: ServeConfig) -> Studio:
    """The studio ``config`` describes, not started (its job launchers and programs loaded)."""
    from backend.assembly import Studio, StudioSettings
    from backend.datadir import default_data_dir
    from backend.rig.rig import RigConfig

    launchers: dict[str, JobLauncher] = {}
    for spec in JOB_LAUNCHERS:
        launchers.update(_load(spec) or {})
    programs: dict[str, ProgramSpec] = {}
    for spec in PROGRAMS:
        programs.update(_load(spec))
    options: dict[str, Any] = {"render": config.images} if config.robot == "twin" else {}
    rig = RigConfig(realtime=config.realtime, images=config.images)
    if config.rig_file is not None:  # a real robot: its box and STS sensor, from the rig file
        options = {"rig": config.rig_file}
        rig = replace(rig, limits=config.rig_file.safety_limits(), sts=config.rig_file.sts)
    settings = StudioSettings(
        data_dir=config.data or default_data_dir(),
        robot=config.robot,
        robot_options=options,
        rig=rig,
    )
    return Studio(settings, job_launchers=launchers, programs=programs)


class _Terminated(Exception):
    """SIGTERM arrived (``kill``, systemd, ``docker stop``): stop as for Ctrl-C."""


def _on_sigterm(signum: int, frame: object) -> None:
    raise _Terminated


def run(config: ServeConfig) -> int:
    from backend import store as st
    from backend.rig.errors import RobotError
    from backend.server import serve

    # uvicorn shuts down gracefully on SIGTERM, then raises the signal again under the
    # handler it found, and Python's default ends the process at once: the studio was
    # never stopped (the recording left for the next start to abort, the robot not told).
    # Under this handler the signal becomes an exception that stops it as Ctrl-C does.
    studio = build_studio(config)
    try:
        studio.start()
    except (RobotError, st.StoreError) as exc:
        log.error("could not start the studio: %s", exc)
        return 1
    main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _on_sigterm) if main else None
    try:
        if config.ui:
            for spec in SERVICES:
                factory = _load(spec)
                try:
                    studio.add_service(factory(studio, config))
                except OSError as exc:  # e.g. the UI port is taken
                    log.error("could not start %s: %s (try another --ui-port)", spec, exc)
                    return 1
        url = f"http://{config.host}:{config.port}"
        log.info("STS Studio: API %s (docs %s/docs), data in %s", url, url, studio.data_dir)
        if config.token:
            log.info("access token required (Authorization: Bearer <token>)")
        level = logging.getLevelName(logging.getLogger().getEffectiveLevel()).lower()
        serve(studio, config.api, log_level=level if level in _UVICORN_LEVELS else "info")
    except (KeyboardInterrupt, _Terminated):
        pass
    finally:
        if previous is not None:  # a second SIGTERM while stopping ends the process
            signal.signal(signal.SIGTERM, previous)
        log.info("stopping")
        studio.stop()
    return 0
