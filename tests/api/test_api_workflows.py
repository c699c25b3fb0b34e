"""The workflows over HTTP: a scripted demo, then a replay of it, through the real server."""

from __future__ import annotations

import time

from api_helpers import served

from backend.workflows.programs import PROGRAMS


def _wait_program(s, started, timeout: float = 60.0) -> dict:
    assert started.status_code == 202, started.text
    run_id = started.json()["id"]
    end = time.monotonic() + timeout
    while True:
        s.http.post("/rig/lease/renew", headers=s.as_client("alice"))
        prog = s.http.get(f"/rig/program/runs/{run_id}").json()
        if prog["status"] in ("succeeded", "failed", "cancelled"):
            return prog
        assert time.monotonic() < end, prog
        time.sleep(0.2)


def test_scripted_demo_and_replay_run_as_programs_over_http(tmp_path):
    # a 30 s deadman: a loaded machine was seen to let the default 3 s lapse between the
    # lease and the first program (the deadman itself is tested in tests/rig)
    with served(tmp_path, robot="twin", realtime=False, programs=PROGRAMS, lease_ttl_s=30.0) as s:
        h = s.as_client("alice")
        assert s.http.post("/rig/lease", headers=h).status_code in (200, 201)
        listed = s.http.get("/rig/programs").json()
        assert {"calibrate", "scripted-demo", "replay"} <= {p["name"] for p in listed}
        r = s.http.post(
            "/rig/programs/scripted-demo", json={"task": "GlassKnobClose", "seed": 2}, headers=h
        )
        done = _wait_program(s, r)
        assert done["status"] == "succeeded", done
        raw_id = done["result"]["episode_id"]
        ep = s.http.get(f"/episodes/{raw_id}").json()
        assert ep["kind"] == "raw" and ep["outcome"] == "success"
        # force matching without a calibration fails with a message; without FM it replays
        r = s.http.post(
            "/rig/programs/replay",
            json={"raw_episode_id": raw_id, "force_matching": True},
            headers=h,
        )
        failed = _wait_program(s, r)
        assert failed["status"] == "failed" and "calibration" in failed["error"]
        r = s.http.post(
            "/rig/programs/replay",
            json={"raw_episode_id": raw_id, "force_matching": False},
            headers=h,
        )
        done = _wait_program(s, r)
        assert done["status"] == "succeeded", done
        rep = s.http.get(f"/episodes/{done['result']['episode_id']}").json()
        assert rep["kind"] == "replay" and rep["parent_id"] == raw_id
        # bad parameters are a 4xx with a message and start nothing
        r = s.http.post("/rig/programs/scripted-demo", json={"task": "Nope"}, headers=h)
        assert 400 <= r.status_code < 500 and "task" in r.text
