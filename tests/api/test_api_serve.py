"""``sts-studio serve`` as a real process: killed with SIGKILL while recording, the database
stays consistent (earlier episodes intact, the killed one aborted on the next open);
Ctrl-C (SIGINT) and SIGTERM stop it cleanly, aborting the episode in progress."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest
from api_helpers import LeaseTokens

from backend import store as st

ROOT = Path(__file__).resolve().parents[2]
H = {"X-Client-Id": "operator"}


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class ServeProcess:
    def __init__(self, data: Path) -> None:
        self.port = _free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        env = {**os.environ, "MUJOCO_GL": "egl", "STS_STUDIO_LOG": "WARNING"}
        cmd = [sys.executable, "-m", "studio.cli", "serve", "--data", str(data)]
        cmd += ["--port", str(self.port), "--no-ui"]
        self.proc = subprocess.Popen(cmd, cwd=ROOT, env=env, stderr=subprocess.PIPE, text=True)
        end = time.monotonic() + 90
        while True:
            try:
                if httpx.get(self.url + "/health", timeout=1).json()["rig_running"]:
                    break
            except httpx.HTTPError:
                pass
            if self.proc.poll() is not None or time.monotonic() > end:
                raise RuntimeError(f"serve did not come up: {self.proc.stderr.read()}")
            time.sleep(0.1)
        self.http = LeaseTokens().install(httpx.Client(base_url=self.url, timeout=30))

    def wait_steps(self, n: int) -> None:
        end = time.monotonic() + 20
        while self.http.get("/rig/state", params={"fresh": True}).json()["recording"]["steps"] < n:
            assert time.monotonic() < end
            time.sleep(0.05)

    def close(self) -> None:
        self.http.close()
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait(10)
        self.proc.stderr.close()


@pytest.fixture
def data(tmp_path: Path) -> Path:
    return tmp_path / "data"


@pytest.fixture
def serve(data: Path) -> Iterator[ServeProcess]:
    p = ServeProcess(data)
    yield p
    p.close()


def test_sigkill_while_recording_keeps_the_database_consistent(
    serve: ServeProcess, data: Path
) -> None:
    http = serve.http
    assert http.post("/rig/lease", headers=H).status_code == 200
    done = http.post("/rig/recording", json={"kind": "raw", "task": "GlassKnobOpen"}, headers=H)
    serve.wait_steps(3)
    first = http.post("/rig/recording/stop", json={"outcome": "success"}, headers=H).json()
    killed = http.post("/rig/recording", json={"kind": "raw", "task": "GlassKnobOpen"}, headers=H)
    serve.wait_steps(3)
    serve.proc.send_signal(signal.SIGKILL)
    serve.proc.wait(10)

    with st.Store.open_in(data) as store:  # opening marks the orphan aborted
        assert store.integrity_check() == "ok"
        kept = st.get_episode(store, episode_id=done.json()["id"])
        assert kept.status == "complete" and kept.step_count == first["step_count"]
        assert len(st.get_steps(store, episode_id=kept.id, images=True)) == kept.step_count
        lost = st.get_episode(store, episode_id=killed.json()["id"])
        assert lost.status == "aborted" and lost.abort_reason == st.INTERRUPTED
        steps = st.get_steps(store, episode_id=lost.id, images=True)
        assert len(steps) == lost.step_count >= 3  # every committed step is whole
        assert all(set(s.images) == {"wrist", "sts"} for s in steps)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["ctrl-c", "sigterm"])
def test_a_stop_signal_stops_cleanly_and_aborts_the_recording(
    serve: ServeProcess, data: Path, sig: signal.Signals
) -> None:
    # SIGTERM is what kill, systemd and docker stop send: the same clean stop as Ctrl-C
    # (before, uvicorn re-raised it after its own shutdown and the process died unstopped)
    http = serve.http
    http.post("/rig/lease", headers=H)
    ep = http.post("/rig/recording", json={"kind": "raw", "task": "FlatHandleOpen"}, headers=H)
    serve.wait_steps(2)
    serve.proc.send_signal(sig)
    assert serve.proc.wait(20) == 0
    with st.Store.open_in(data, recover=False) as store:
        row = st.get_episode(store, episode_id=ep.json()["id"])
        assert row.status == "aborted" and "rig stopped" in row.abort_reason
