"""``serve --robot panda --rig rig.toml`` over real HTTP, on the panda_py fake with video
files as cameras: teach records a raw demo by hand, a replay commands its poses to the
robot, the workspace box refuses a target outside it."""

from __future__ import annotations

import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import numpy as np
import pytest

from backend.server import ServerThread
from sim.configs import ConfigError
from studio.serve import ServeConfig, build_studio
from tests.fakes import fake_panda_py
from tests.rig.panda_rig import write_rig

HOST = "172.16.0.10"
OP = {"X-Client-Id": "operator"}  # the lease holder's header (one place to change)


@pytest.fixture
def http(tmp_path: Path) -> Iterator[httpx.Client]:
    rig = write_rig(tmp_path / "rig", HOST)
    config = ServeConfig(data=tmp_path / "data", robot="panda", rig=rig, port=0, ui=False)
    studio = build_studio(config).start()
    try:
        server = ServerThread(studio, config.api).start()
        try:
            with httpx.Client(base_url=server.url, timeout=30) as client:
                lease = client.post("/rig/lease", headers=OP)
                assert lease.status_code == 200, lease.text
                client.headers["X-Lease-Token"] = lease.json()["token"]  # the holder's secret
                yield client
        finally:
            server.stop()
    finally:
        studio.stop()


def _post(http: httpx.Client, path: str, body: dict[str, Any] | None = None) -> Any:
    r = http.post(path, json=body, headers=OP)
    assert r.status_code < 300, r.text
    return r.json()


def _next_state(http: httpx.Client) -> dict[str, Any]:
    return http.get("/rig/state", params={"fresh": True}).json()


def _wait_run(http: httpx.Client, run_id: int, timeout: float = 60.0) -> dict[str, Any]:
    end = time.monotonic() + timeout
    while True:
        http.post("/rig/lease/renew", headers=OP)
        run = http.get(f"/rig/program/runs/{run_id}").json()
        if run["status"] in ("succeeded", "failed", "cancelled"):
            return run
        assert time.monotonic() < end, run
        time.sleep(0.1)


def test_serve_on_the_panda_teaches_replays_and_keeps_the_box(http: httpx.Client) -> None:
    health = http.get("/health").json()
    assert health["rig_running"]
    arm = fake_panda_py.ARMS[HOST]
    state = _next_state(http)
    assert state["kind"] == "hardware"
    arm.wrench = [0.5, 0.0, -3.0, 0.0, 0.1, 0.0]  # the robot's own estimate, over HTTP too
    assert _next_state(http)["external_wrench"] == pytest.approx(arm.wrench)
    arm.wrench = [0.0] * 6

    # teach: start joints, freedrive, record while someone moves the arm by hand
    _post(http, "/rig/reset", {"task": "FlatHandleOpen"})
    _post(http, "/rig/freedrive", {"on": True})
    episode = _post(http, "/rig/recording", {"kind": "raw", "task": "FlatHandleOpen"})
    for _ in range(8):
        arm.push([0.004, 0.002, 0.0])
        _next_state(http)
    raw = _post(http, "/rig/recording/stop", {"outcome": "success"})
    _post(http, "/rig/freedrive", {"on": False})
    assert raw["id"] == episode["id"] and raw["status"] == "complete"
    steps = http.get(f"/episodes/{raw['id']}/steps").json()
    assert len(steps) == raw["step_count"] >= 8
    path = np.array([s["measured_pose"][:3] for s in steps])
    assert np.linalg.norm(path[-1] - path[0]) > 0.02  # the demo recorded the hand's motion
    assert all(set(s["frames"]) == {"wrist", "sts"} for s in steps)
    assert all(s["sts_mode"] == "tactile" and s["wrench"] is not None for s in steps)

    # replay: back to the demo's start joints, then the demo's poses commanded in turn
    moves = len(arm.joint_moves)
    started = _post(
        http,
        "/rig/programs/replay",
        {"raw_episode_id": raw["id"], "force_matching": False, "labels": "tactile"},
    )
    run = _wait_run(http, started["id"])
    assert run["status"] == "succeeded", run
    assert len(arm.joint_moves) == moves + 1
    assert np.allclose(arm.joint_moves[-1], raw["start_joints"])
    commanded = np.array([c[0] for c in arm.controller.controls])  # type: ignore[union-attr]
    for pose in path[1:]:
        assert np.min(np.linalg.norm(commanded - pose, axis=1)) < 1e-6
    replay = http.get(f"/episodes/{run['result']['episode_id']}").json()
    assert replay["kind"] == "replay" and replay["parent_id"] == raw["id"]
    assert replay["outcome"] == "unknown"  # on hardware the operator decides

    # the workspace box: a target below it is refused and reaches nothing
    sent = len(arm.controller.controls)  # type: ignore[union-attr]
    quat = _next_state(http)["tool_quat"]
    r = http.post("/rig/pose", json={"pos": [0.46, 0.0, 0.25], "quat": quat}, headers=OP)
    assert r.status_code == 422 and "outside the workspace box" in r.text
    assert len(arm.controller.controls) == sent  # type: ignore[union-attr]


def test_serve_refuses_a_panda_without_a_valid_rig_file(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r"--robot panda needs --rig"):
        ServeConfig(robot="panda", ui=False)
    bad = tmp_path / "rig.toml"
    bad.write_text('[robot]\nip = "172.16.0.2"\n[led]\nkind = "usb"\n')
    with pytest.raises(ConfigError, match=r"led\.kind: 'usb' is not valid; valid: manual, serial"):
        ServeConfig(robot="panda", rig=bad, ui=False)
