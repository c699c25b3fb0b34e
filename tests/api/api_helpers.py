"""Start a studio and its HTTP server for a test; record episodes through the rig routes."""

from __future__ import annotations

import contextlib
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import httpx

from backend.api.settings import ApiSettings
from backend.rig.rig import RigConfig
from backend.server import ServerThread, Studio, StudioSettings
from tests.fakes.fake_panda import FakePanda


@dataclass
class Served:
    studio: Studio
    server: ServerThread
    http: httpx.Client

    @property
    def url(self) -> str:
        return self.server.url

    def as_client(self, client_id: str) -> dict[str, str]:
        return {"X-Client-Id": client_id}


@contextlib.contextmanager
def served(
    data_dir: Path,
    *,
    robot: str = "fake",
    api: ApiSettings | None = None,
    token: str | None = None,
    programs: dict[str, Any] | None = None,
    **rig: Any,
) -> Iterator[Served]:
    """robot: ``fake`` (tests.fakes.FakePanda) or ``twin`` (rendering)."""
    factory = FakePanda if robot == "fake" else None
    settings = StudioSettings(data_dir=data_dir, robot="twin", rig=RigConfig(**rig))
    studio = Studio(settings, robot_factory=factory, programs=programs).start()
    try:
        server = ServerThread(studio, api or ApiSettings(port=0)).start()
        headers = {"Authorization": f"Bearer {token}"} if token else {}
        try:
            with httpx.Client(base_url=server.url, headers=headers, timeout=30) as http:
                yield Served(studio, server, http)
        finally:
            server.stop()
    finally:
        studio.stop()


def record(
    s: Served,
    client_id: str,
    *,
    kind: str = "raw",
    task: str = "FlatHandleOpen",
    outcome: str = "success",
    labels: tuple[str, ...] = (),
    steps: int = 3,
    failure_reason: str | None = None,
) -> dict[str, Any]:
    """Record one episode of at least ``steps`` steps through the HTTP rig routes."""
    h = s.as_client(client_id)
    r = s.http.post(
        "/rig/recording", json={"kind": kind, "task": task, "labels": list(labels)}, headers=h
    )
    assert r.status_code == 201, r.text
    episode_id = r.json()["id"]
    end = time.monotonic() + 10
    while s.http.get("/rig/state", params={"fresh": True}).json()["recording"]["steps"] < steps:
        assert time.monotonic() < end, "the rig did not record steps"
        time.sleep(0.02)
    body: dict[str, Any] = {"outcome": outcome}
    if failure_reason:
        body["failure_reason"] = failure_reason
    r = s.http.post("/rig/recording/stop", json=body, headers=h)
    assert r.status_code == 200, r.text
    assert r.json()["id"] == episode_id
    return r.json()
