"""Operator inputs over HTTP alone: the Mode switch during a replay, the hand target and
Finish of a teach, and the operator's verdict, on the twin through the real server."""

from __future__ import annotations

import time
from collections.abc import Iterator

import pytest
from api_helpers import Served, served

from backend.workflows.programs import PROGRAMS

ALICE = {"X-Client-Id": "alice"}


@pytest.fixture(scope="module")
def s(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Served]:
    with served(
        tmp_path_factory.mktemp("operator"),
        robot="twin",
        realtime=True,
        speed=3.0,
        lease_ttl_s=60.0,
        programs=PROGRAMS,
    ) as srv:
        assert srv.http.post("/rig/lease", headers=ALICE).status_code == 200
        yield srv


def _start(s: Served, name: str, body: dict) -> int:
    r = s.http.post(f"/rig/programs/{name}", json=body, headers=ALICE)
    assert r.status_code == 202, r.text
    return r.json()["id"]


def _wait(s: Served, run_id: int, until=None, timeout: float = 120.0) -> dict:
    """The run once it ended (or once ``until(run)`` holds)."""
    end = time.monotonic() + timeout
    while True:
        run = s.http.get(f"/rig/program/runs/{run_id}").json()
        if run["status"] in ("succeeded", "failed", "cancelled") or (until and until(run)):
            return run
        assert time.monotonic() < end, run
        time.sleep(0.05)


@pytest.fixture(scope="module")
def raw_id(s: Served) -> int:
    run = _wait(s, _start(s, "scripted-demo", {"task": "GlassKnobOpen", "seed": 1}))
    assert run["status"] == "succeeded" and run["result"]["outcome"] == "success", run
    return run["result"]["episode_id"]


def _reached(prefix: str, step: int):
    """The run's progress message starts with ``prefix`` and its first number after it
    is at least ``step`` (at speed 3 a step lasts 33 ms, shorter than one poll, so
    waiting for one exact count can miss it and wait out the whole program)."""

    def at(run: dict) -> bool:
        msg = run["message"]
        return msg.startswith(prefix) and int(msg[len(prefix) :].split()[0]) >= step

    return at


def _teaching(step: int):
    return _reached("teaching:", step)


def _replaying(step: int):
    return _reached("replaying step", step)


def test_mode_switch_over_http_lands_on_the_next_step(s: Served, raw_id: int) -> None:
    # no program running: refused with what to do, nothing changes
    r = s.http.post("/rig/mode-switch", headers=ALICE)
    assert r.status_code == 409 and "no program is running" in r.json()["detail"]
    run_id = _start(
        s, "replay", {"raw_episode_id": raw_id, "force_matching": False, "labels": "operator"}
    )
    run = _wait(s, run_id, until=_replaying(8))
    assert run["operator"]["accepts"] == ["mode_switch", "verdict"]
    # a client that copies the holder's id but has no token changes nothing
    r = s.http.post("/rig/mode-switch", headers={"X-Client-Id": "alice", "X-Lease-Token": "guess"})
    assert r.status_code in (409, 423), r.text
    pressed_at = int(s.http.get(f"/rig/program/runs/{run_id}").json()["message"].split()[2])
    r = s.http.post("/rig/mode-switch", headers=ALICE)
    assert r.status_code == 200, r.text
    run = _wait(s, run_id, until=lambda run: run["operator"]["switch"] is not None)
    again = s.http.post("/rig/mode-switch", headers=ALICE)
    if run["status"] == "running":  # one press per replay
        assert again.status_code == 409 and "already switched" in again.json()["detail"]
    run = _wait(s, run_id)
    assert run["status"] == "succeeded", run
    switch = run["operator"]["switch"]
    assert switch["client"] == "alice" and switch["latency_ms"] is not None
    result = run["result"]
    assert result["switch_step"] == switch["step"]
    # the press arrived during a step at or after the one the message named: it lands on
    # the first step that begins after it
    assert pressed_at <= result["switch_step"] <= pressed_at + 3, (pressed_at, result)
    steps = s.http.get(f"/episodes/{result['episode_id']}/steps").json()
    labels = [st["mode_label"] for st in steps]
    assert labels.index("tactile") == result["switch_step"]
    assert set(labels[: result["switch_step"]]) == {"visual"}


def test_a_replay_without_operator_labels_refuses_the_switch(s: Served, raw_id: int) -> None:
    run_id = _start(s, "replay", {"raw_episode_id": raw_id, "force_matching": False})
    _wait(s, run_id, until=_replaying(3))
    r = s.http.post("/rig/mode-switch", headers=ALICE)
    assert r.status_code == 409
    assert "takes no Mode switch" in r.json()["detail"] and "verdict" in r.json()["detail"]
    # Finish with a verdict: a replay takes no Finish, so neither part happens
    r = s.http.post("/rig/program/finish", json={"outcome": "failure"}, headers=ALICE)
    assert r.status_code == 409 and "takes no Finish" in r.json()["detail"]
    run = _wait(s, run_id)
    assert run["status"] == "succeeded" and run["operator"]["verdict"] is None


def test_bad_replay_and_verdict_bodies_are_refused(s: Served, raw_id: int) -> None:
    for body, field in (
        ({"raw_episode_id": raw_id, "labels": "telepathy"}, "labels"),
        ({"raw_episode_id": raw_id, "speed": 4}, "speed"),
        ({"raw_episode_id": raw_id, "count_in_s": 60}, "count_in_s"),
    ):
        r = s.http.post("/rig/programs/replay", json=body, headers=ALICE)
        assert r.status_code == 422 and field in r.json()["detail"], r.text
    r = s.http.post("/rig/verdict", json={"outcome": "maybe"}, headers=ALICE)
    assert r.status_code == 422 and "outcome" in r.text


def test_the_operators_verdict_overrides_the_twins_check_and_is_recorded(s: Served) -> None:
    # a plain replay slips off the knob on the twin, as on the real rig: the check will
    # say failure, and the operator, who saw it otherwise, says success
    run = _wait(s, _start(s, "scripted-demo", {"task": "GlassKnobClose", "seed": 2}))
    assert run["result"]["outcome"] == "success", run
    close_id = run["result"]["episode_id"]
    run_id = _start(s, "replay", {"raw_episode_id": close_id, "force_matching": False})
    _wait(s, run_id, until=_replaying(3))
    r = s.http.post(
        "/rig/verdict", json={"outcome": "success", "reason": "closed by hand"}, headers=ALICE
    )
    assert r.status_code == 200, r.text
    run = _wait(s, run_id)
    assert run["status"] == "succeeded", run
    assert run["operator"]["verdict"]["by"] == "alice"
    ep = s.http.get(f"/episodes/{run['result']['episode_id']}").json()
    assert ep["outcome"] == "success"
    assert "operator verdict: success (closed by hand)" in ep["notes"] and "by alice" in ep["notes"]
    assert "the automatic check said failure" in ep["notes"]


def test_teach_over_http_with_the_hand_target_and_finish(s: Served) -> None:
    assert s.http.post("/rig/reset", json={"task": "FlatHandleOpen", "seed": 1}, headers=ALICE)
    run_id = _start(s, "teach", {"task": "FlatHandleOpen", "seed": 1})
    state = s.http.get("/rig/state", params={"fresh": True}).json()
    start = state["tool_pos"]
    target = [start[0], start[1], start[2] + 0.03]  # 3 cm up: the hand pulls the wrist
    r = s.http.post(
        "/rig/hand-target", json={"pos": target, "quat": state["tool_quat"]}, headers=ALICE
    )
    assert r.status_code == 200, r.text
    _wait(s, run_id, until=_teaching(5))
    r = s.http.post(
        "/rig/program/finish", json={"outcome": "failure", "reason": "wrong way"}, headers=ALICE
    )
    assert r.status_code == 200, r.text
    run = _wait(s, run_id)
    assert run["status"] == "succeeded", run
    ep = s.http.get(f"/episodes/{run['result']['episode_id']}").json()
    assert ep["kind"] == "raw" and ep["status"] == "complete" and ep["step_count"] >= 5
    assert ep["outcome"] == "failure" and "operator verdict: failure (wrong way)" in ep["notes"]
    steps = s.http.get(f"/episodes/{ep['id']}/steps").json()
    rise = steps[-1]["measured_pose"][2] - start[2]
    assert rise > 0.005, rise  # the wrist followed the hand up
    # Finish with nothing running is refused
    r = s.http.post("/rig/program/finish", json={}, headers=ALICE)
    assert r.status_code == 409 and "no program is running" in r.json()["detail"]
