"""The live rig through HTTP and the WebSocket, on the twin: the stream rate, the lease
between two clients, the deadman, and refused commands that change nothing."""

from __future__ import annotations

import json
import logging
import time
from collections.abc import Iterator

import httpx
import pytest
from api_helpers import Served, served
from websockets.sync.client import connect

A, B = {"X-Client-Id": "alice"}, {"X-Client-Id": "bob"}


@pytest.fixture(scope="module")
def s(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Served]:
    with served(tmp_path_factory.mktemp("rig"), robot="twin", lease_ttl_s=2.0) as srv:
        yield srv


@pytest.fixture
def alice(s: Served) -> Iterator[None]:
    assert s.http.post("/rig/lease", headers=A).status_code == 200
    yield
    s.http.delete("/rig/lease", headers=A)


def test_stream_delivers_ten_snapshots_a_second_with_images(s: Served) -> None:
    url = s.url.replace("http://", "ws://") + "/rig/stream?images=jpeg"
    with connect(url) as ws:
        first = json.loads(ws.recv(timeout=5))
        assert first["images"]["wrist"]["media_type"] == "image/jpeg"
        t0, seqs = time.monotonic(), [first["seq"]]
        while (last := time.monotonic()) - t0 < 2.0:
            seqs.append(json.loads(ws.recv(timeout=5))["seq"])
    rate = (len(seqs) - 1) / (last - t0)
    assert rate >= 9.0, f"{rate:.1f} snapshots/s"
    assert seqs == sorted(set(seqs))  # every message is a newer snapshot


def test_two_clients_are_serialised_by_the_lease(s: Served, alice: None) -> None:
    r = s.http.post("/rig/action", json={"delta": [0, 0, -0.005, 0, 0, 0]}, headers=A)
    assert r.status_code == 200, r.text
    before = s.http.get("/rig/state", params={"fresh": True}).json()["desired_pos"]
    r = s.http.post("/rig/action", json={"delta": [0, 0, -0.005, 0, 0, 0]}, headers=B)
    assert (
        r.status_code == 423 and "'alice'" in r.json()["detail"] and r.json()["holder"] == "alice"
    )
    assert s.http.post("/rig/lease", headers=B).status_code == 423
    assert s.http.get("/rig/state", params={"fresh": True}).json()["desired_pos"] == pytest.approx(
        before, abs=1e-9
    )
    assert s.http.delete("/rig/lease", headers=A).status_code == 200
    r = s.http.post("/rig/action", json={"delta": [0] * 6}, headers=B)
    assert r.status_code == 409 and "acquire" in r.json()["detail"]
    assert s.http.post("/rig/lease", headers=B).json()["holder"] == "bob"
    assert s.http.post("/rig/action", json={"delta": [0] * 6}, headers=B).status_code == 200
    assert s.http.delete("/rig/lease", headers=B).status_code == 200


def test_copying_the_holders_client_id_is_refused_and_changes_nothing(
    s: Served, alice: None, caplog: pytest.LogCaptureFixture
) -> None:
    """The id every browser is shown is a label: without alice's token a caller that
    sends ``X-Client-Id: alice`` gets 423 for every motion route, cannot take, renew or
    release the lease, and the refusals are logged."""
    caplog.set_level(logging.WARNING, logger="backend.rig.lease")
    before = s.http.get("/rig/state", params={"fresh": True}).json()
    with httpx.Client(base_url=s.url, timeout=30) as copier:  # knows the id, not the token
        for path, body in (
            ("/rig/reset", {"task": "GlassKnobClose", "seed": 4}),
            ("/rig/action", {"delta": [0, 0, -0.005, 0, 0, 0]}),
            ("/rig/freedrive", {"on": True}),
            ("/rig/hand-target", {"pos": [0.4, 0.0, 0.4]}),
            ("/rig/recording", {"kind": "raw", "task": "GlassKnobClose"}),
            ("/rig/lease/renew", None),
        ):
            for token in (None, "alice", "x" * 32):
                h = {"X-Client-Id": "alice"} | ({"X-Lease-Token": token} if token else {})
                r = copier.post(path, json=body, headers=h)
                assert r.status_code == 423, (path, token, r.text)
                assert r.json()["holder"] == "alice" and "token" in r.json()["detail"]
        assert copier.post("/rig/lease", headers={"X-Client-Id": "alice"}).status_code == 423
        assert copier.delete("/rig/lease", headers={"X-Client-Id": "alice"}).status_code == 423
    after = s.http.get("/rig/state", params={"fresh": True}).json()
    for key in ("task", "seed", "resets", "freedrive", "recording"):
        assert after[key] == before[key], key
    assert after["desired_pos"] == pytest.approx(before["desired_pos"], abs=1e-9)
    assert after["lease"]["holder"] == "alice" and "token" not in after["lease"]
    assert "reset the scene" in caplog.text and "'alice'" in caplog.text
    # the real alice, with the token she was given, still commands the rig
    r = s.http.post("/rig/reset", json={"task": "GlassKnobClose", "seed": 4}, headers=A)
    assert r.status_code == 200, r.text


def test_deadman_stops_freedrive_when_the_holder_goes_quiet(s: Served) -> None:
    s.http.post("/rig/lease", headers=A)
    assert s.http.post("/rig/freedrive", json={"on": True}, headers=A).status_code == 200
    assert s.http.post("/rig/lease/renew", headers=A).status_code == 200
    end = time.monotonic() + 5
    while s.http.get("/rig/state", params={"fresh": True}).json()["lease"]["holder"] is not None:
        assert time.monotonic() < end, "the lease did not expire"
        time.sleep(0.05)
    time.sleep(0.25)
    state = s.http.get("/rig/state", params={"fresh": True}).json()
    assert not state["freedrive"] and state["lease"]["holder"] is None
    assert s.http.post("/rig/lease/renew", headers=A).status_code == 409


def test_reset_and_unknown_task(s: Served, alice: None) -> None:
    r = s.http.post("/rig/reset", json={"task": "FlatHandleOpen", "seed": 2}, headers=A)
    assert r.status_code == 200, r.text
    assert s.http.get("/rig/state", params={"fresh": True}).json()["task"] == "FlatHandleOpen"
    r = s.http.post("/rig/reset", json={"task": "Fridge", "seed": 0}, headers=A)
    assert r.status_code == 422 and "GlassKnobOpen" in r.json()["detail"]
    tasks = [t["name"] for t in s.http.get("/tasks").json()]
    assert "FlatHandleOpen" in tasks


@pytest.mark.parametrize(
    ("path", "body", "expect"),
    [
        ("/rig/pose", {"pos": [3.0, 0.0, 0.5], "quat": [1, 0, 0, 0]}, "workspace box"),
        ("/rig/pose", {"pos": [0.5, 0.0, 0.5], "quat": [0, 0, 0, 0]}, "unit norm"),
        ("/rig/pose", {"pos": [0.5, 0.0], "quat": [1, 0, 0, 0]}, "at least 3"),
        ("/rig/action", {"delta": [0.3, 0, 0, 0, 0, 0]}, "per-step cap"),
        ("/rig/action", {"delta": ["a", 0, 0, 0, 0, 0]}, "number"),
        ("/rig/action", {"delta": [0, 0, 0, 0, 0, 0], "extra": 1}, "Extra inputs"),
        ("/rig/freedrive", {"on": "yes"}, "boolean"),
        ("/rig/sts-mode", {"mode": "infrared"}, "visual"),
        ("/rig/joints", {"q": [0, 0, 0, 0, 0, 0, 0]}, "joint 4"),
        ("/rig/reset", {"task": "FlatHandleOpen", "seed": "3"}, "integer"),
    ],
)
def test_refused_commands_say_why_and_change_nothing(
    s: Served, alice: None, path: str, body: dict, expect: str
) -> None:
    before = s.http.get("/rig/state", params={"fresh": True}).json()
    r = s.http.post(path, json=body, headers=A)
    assert r.status_code == 422, r.text
    assert expect in r.text
    after = s.http.get("/rig/state", params={"fresh": True}).json()
    for key in ("desired_pos", "desired_quat"):
        assert after[key] == pytest.approx(before[key], abs=1e-9), key
    for key in ("freedrive", "sts_mode", "task", "seed"):
        assert after[key] == before[key], key


def test_malformed_json_is_a_422_with_a_message(s: Served, alice: None) -> None:
    r = s.http.post(
        "/rig/action", content=b'{"delta": [0, 0', headers={**A, "content-type": "application/json"}
    )
    assert r.status_code == 422 and "JSON" in r.text
    r = s.http.post("/rig/action", json={"delta": [0] * 6}, headers={"X-Client-Id": "../etc"})
    assert r.status_code == 422 and "client id" in r.json()["detail"]
    assert s.http.post("/rig/action", json={"delta": [0] * 6}).status_code == 422  # no client id


def test_latest_image_and_state_with_images(s: Served) -> None:
    r = s.http.get("/rig/images/sts", params={"format": "png"})
    assert r.status_code == 200 and r.content[:4] == b"\x89PNG"
    state = s.http.get("/rig/state", params={"images": "jpeg"}).json()
    assert set(state["images"]) == {"sts", "wrist"}
    assert s.http.get("/rig/images/depth").status_code == 422
