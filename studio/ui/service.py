"""The UI as a studio service: ``create_service(studio, config) -> UiService``.

``sts-studio serve`` calls :func:`create_service` after the rig started and
:meth:`UiService.start` (non-blocking: viser serves from its own threads) listens on
``config.host:config.ui_port``; :meth:`UiService.stop` closes it before the rig stops.
"""

from __future__ import annotations

import logging
from typing import TYPE_CHECKING, Any

from studio.ui.app import UiApp

if TYPE_CHECKING:
    from studio.ui.protocols import StudioView

log = logging.getLogger(__name__)


class UiService:
    def __init__(self, studio: StudioView, host: str, port: int) -> None:
        self.studio = studio
        self.host, self.port = host, port
        self.app: UiApp | None = None

    def start(self) -> None:
        self.app = UiApp(self.studio, self.host, self.port).start()
        got = self.app.server.get_port()
        if self.port and got != self.port:  # viser moves on to the next free port
            log.warning(
                "UI port %d is taken; the browser UI is on %s instead", self.port, self.app.url
            )
        else:
            log.info("browser UI on %s", self.app.url)

    def stop(self) -> None:
        if self.app is not None:
            self.app.stop()
            stats = self.app.tick_stats()
            log.info(
                "UI stopped after %d ticks: %.1f ms mean, %.1f ms p95 per tick",
                stats["ticks"],
                stats["mean_ms"],
                stats["p95_ms"],
            )
            self.app = None

    @property
    def url(self) -> str:
        assert self.app is not None, "start the UI first"
        return self.app.url


def create_service(studio: StudioView, config: Any) -> UiService:
    """The studio's SERVICES hook (see :mod:`studio.serve`)."""
    return UiService(studio, config.host, config.ui_port)
