"""Programs the studio offers, started over HTTP under the lease, watched and cancelled."""

from __future__ import annotations

import time
from collections.abc import Iterator

import pytest
from api_helpers import Served, served
from pydantic import BaseModel, ConfigDict, Field

from backend.assembly import ProgramSpec

H = {"X-Client-Id": "op"}


class PressParams(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)
    steps: int = Field(ge=1, le=1000)
    task: str = "FlatHandleOpen"


def press(robot, ctx, steps: int, task: str):
    ctx.begin_episode(kind="raw", task=task)
    for i in range(steps):
        robot.apply_action([0.0, 0.0, 0.002, 0.0, 0.0, 0.0])
        ctx.report(i / steps, f"pressing {i}")
        yield
    return ctx.finish_episode(outcome="success").id


@pytest.fixture(scope="module")
def s(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Served]:
    programs = {"press": ProgramSpec(press, PressParams, "press along the tool axis")}
    with served(
        tmp_path_factory.mktemp("programs"), programs=programs, speed=5.0, lease_ttl_s=30.0
    ) as srv:
        yield srv


def _wait_done(s: Served) -> dict:
    end = time.monotonic() + 10
    while (p := s.http.get("/rig/program").json()) is not None:
        assert time.monotonic() < end
        time.sleep(0.02)
    return p


def test_listed_with_their_parameters(s: Served) -> None:
    (info,) = s.http.get("/rig/programs").json()
    assert info["name"] == "press" and "steps" in info["params"]["properties"]


def test_start_watch_and_record(s: Served) -> None:
    assert s.http.post("/rig/programs/press", json={"steps": 4}, headers=H).status_code == 409
    s.http.post("/rig/lease", headers=H)
    r = s.http.post("/rig/programs/press", json={"steps": 5}, headers=H)
    assert r.status_code == 202, r.text
    assert r.json()["status"] == "running"
    _wait_done(s)
    (ep,) = s.http.get("/episodes").json()["items"]
    assert ep["status"] == "complete" and ep["step_count"] == 5


def test_bad_parameters_and_unknown_programs(s: Served) -> None:
    s.http.post("/rig/lease", headers=H)
    r = s.http.post("/rig/programs/press", json={"steps": "many"}, headers=H)
    assert r.status_code == 422 and "steps" in r.json()["detail"]
    r = s.http.post("/rig/programs/dance", json={}, headers=H)
    assert r.status_code == 404 and "press" in r.json()["detail"]


def test_cancel_over_http(s: Served) -> None:
    s.http.post("/rig/lease", headers=H)
    r = s.http.post("/rig/programs/press", json={"steps": 20, "task": "GlassKnobOpen"}, headers=H)
    assert r.status_code == 202, r.text
    while not s.http.get("/rig/program").json()["message"]:  # it has begun its episode
        time.sleep(0.01)
    assert s.http.post("/rig/program/cancel", headers={"X-Client-Id": "other"}).status_code == 423
    r = s.http.post("/rig/program/cancel", headers=H)
    assert r.status_code == 200
    _wait_done(s)
    latest = s.http.get("/episodes", params={"limit": 1}).json()["items"][0]
    assert latest["status"] == "aborted" and "cancelled by op" in latest["abort_reason"]
