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
from backend.assembly import Studio, StudioSettings
from backend.rig.rig import RigConfig
from backend.server import ServerThread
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
        """Headers of ``client_id``; its lease token is added by :class:`LeaseTokens`."""
        return {"X-Client-Id": client_id}


class LeaseTokens:
    """httpx event hooks that make a client keep its lease tokens, as a well-behaved
    caller does: the token ``POST /rig/lease`` returns is remembered for that response's
    ``X-Client-Id`` and sent as ``X-Lease-Token`` with that id's later requests (unless a
    request sets its own). A request without ``X-Client-Id`` or with another id gets no
    token: copying the holder's id is *not* enough (see test_api_rig)."""

    def __init__(self) -> None:
        self.tokens: dict[str, str] = {}

    def install(self, http: httpx.Client) -> httpx.Client:
        http.event_hooks["request"].append(self._request)
        http.event_hooks["response"].append(self._response)
        return http

    def _request(self, request: httpx.Request) -> None:
        who = request.headers.get("X-Client-Id")
        if who in self.tokens and "X-Lease-Token" not in request.headers:
            request.headers["X-Lease-Token"] = self.tokens[who]

    def _response(self, response: httpx.Response) -> None:
        req = response.request
        if req.url.path != "/rig/lease" or response.status_code != 200:
            return
        who = req.headers.get("X-Client-Id", "")
        if req.method == "POST":
            response.read()
            self.tokens[who] = response.json()["token"]
        elif req.method == "DELETE":
            self.tokens = {
                k: v for k, v in self.tokens.items() if v != req.headers.get("X-Lease-Token")
            }


@contextlib.contextmanager
def served(
    data_dir: Path,
    *,
    robot: str = "fake",
    api: ApiSettings | None = None,
    token: str | None = None,
    programs: dict[str, Any] | None = None,
    job_launchers: dict[str, Any] | None = None,
    **rig: Any,
) -> Iterator[Served]:
    """robot: ``fake`` (tests.fakes.FakePanda) or ``twin`` (rendering)."""
    factory = FakePanda if robot == "fake" else None
    settings = StudioSettings(data_dir=data_dir, robot="twin", rig=RigConfig(**rig))
    studio = Studio(
        settings, robot_factory=factory, programs=programs, job_launchers=job_launchers
    ).start()
    try:
        server = ServerThread(studio, api or ApiSettings(port=0)).start()
        headers = {"Authorization": f"Bearer {token}"} if token else {}
        try:
            with httpx.Client(base_url=server.url, headers=headers, timeout=30) as http:
                LeaseTokens().install(http)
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
