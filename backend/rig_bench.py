"""``sts-studio bench rig``: the live rig's figures through the real server.

It lives beside :mod:`backend.server` rather than in :mod:`backend.rig`: it assembles a
whole studio and its HTTP API, which the rig package must not import.

Starts a studio (the twin, rendering, real time at 10 Hz) and its HTTP API on a free
loopback port, takes the lease, records an episode while a WebSocket client reads the
stream, and reports: stream_hz (snapshots per second a client receives, with JPEG
images), tick_ms (the rig thread's cost per 10 Hz period: physics, both cameras, STS
processing, recording the step; mean and p95), action_rtt_ms (an HTTP action command,
median) and overruns (periods that ran late). Targets: stream_hz >= 9.5, tick_ms p95 <=
50 (half a period), action_rtt_ms <= 20. The scratch data folder is removed afterwards.
"""

from __future__ import annotations

import json
import shutil
import statistics
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

from sim.configs import ConfigError

TARGETS = {"stream_hz": (">=", 9.5), "tick_ms_p95": ("<=", 50.0), "action_rtt_ms": ("<=", 20.0)}


@dataclass
class BenchRigConfig:
    seconds: float = field(default=3.0, metadata={"help": "how long to read the stream (s)"})
    record: bool = field(default=True, metadata={"help": "record an episode meanwhile"})
    data: Path | None = field(
        default=None, metadata={"help": "where the scratch data folder goes (default: /tmp)"}
    )
    json: bool = field(default=False, metadata={"help": "print one JSON object as the last line"})

    def __post_init__(self) -> None:
        if not 0.5 <= self.seconds <= 60:
            raise ConfigError(f"--seconds {self.seconds}: must be in 0.5..60")


def measure(config: BenchRigConfig) -> dict[str, object]:
    import httpx
    from websockets.sync.client import connect

    from backend.api.settings import ApiSettings
    from backend.assembly import Studio, StudioSettings
    from backend.server import ServerThread

    scratch = Path(tempfile.mkdtemp(prefix="bench-rig-", dir=config.data))
    h = {"X-Client-Id": "bench"}
    try:
        with (
            Studio(StudioSettings(data_dir=scratch)) as studio,
            ServerThread(studio, ApiSettings(port=0)) as server,
            httpx.Client(base_url=server.url, timeout=30) as http,
        ):
            grant = http.post("/rig/lease", headers=h)
            grant.raise_for_status()
            h["X-Lease-Token"] = grant.json()["token"]
            http.post("/rig/reset", json={"task": "FlatHandleOpen", "seed": 0}, headers=h)
            if config.record:
                http.post("/rig/recording", json={"kind": "raw"}, headers=h).raise_for_status()
            rig = studio.rig
            assert rig is not None
            overruns0 = rig.overruns
            ticks, arrivals = [], []
            url = server.url.replace("http://", "ws://") + "/rig/stream?images=jpeg"
            with connect(url) as ws:
                ws.recv(timeout=5)
                t0 = time.monotonic()
                while time.monotonic() - t0 < config.seconds:
                    msg = json.loads(ws.recv(timeout=5))
                    arrivals.append(time.monotonic())
                    ticks.append(msg["tick_ms"])
                    if len(arrivals) % 5 == 0:
                        http.post("/rig/lease/renew", headers=h)
            rtts = []
            for _ in range(20):
                t = time.perf_counter()
                http.post("/rig/action", json={"delta": [0.0] * 6}, headers=h).raise_for_status()
                rtts.append((time.perf_counter() - t) * 1e3)
            if config.record:
                http.post("/rig/recording/stop", json={}, headers=h).raise_for_status()
            overruns = rig.overruns - overruns0
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    ticks.sort()
    figures: dict[str, object] = {
        "stream_hz": round((len(arrivals) - 1) / (arrivals[-1] - arrivals[0]), 2),
        "tick_ms_mean": round(statistics.fmean(ticks), 2),
        "tick_ms_p95": round(ticks[int(0.95 * (len(ticks) - 1))], 2),
        "action_rtt_ms": round(statistics.median(rtts), 2),
        "overruns": overruns,
        "recording": config.record,
    }
    figures["meets_targets"] = all(
        (figures[k] >= v) if op == ">=" else (figures[k] <= v)  # type: ignore[operator]
        for k, (op, v) in TARGETS.items()
    )
    return figures


def run(config: BenchRigConfig) -> int:
    figures = measure(config)
    print(f"{'figure':<16}{'value':>10}  target")
    for k, val in figures.items():
        op, target = TARGETS.get(k, ("", None))
        print(f"{k:<16}{val!s:>10}  {op + ' ' + str(target) if target is not None else ''}")
    if config.json:
        print(json.dumps(figures))
    return 0
