"""``sts-studio bench idle``: what an idle studio costs the machine.

Starts ``sts-studio serve`` on the twin (real time, free loopback ports, a scratch data
folder), waits until its API answers and ``--warmup-s`` more, then reads the process's
CPU time (user + system, all its threads, from ``/proc/<pid>/stat``) over ``--seconds``:
``cpu_percent_of_a_core`` is that CPU time over the wall time. Nobody watches (no browser,
no stream) and nothing records, so the rig steps the twin at 10 Hz without rendering its
cameras. Target (issue 16): under 5 % of a core.

It lives beside :mod:`backend.server` rather than in :mod:`backend.rig`: it measures a
whole ``sts-studio serve`` process (a subprocess of :mod:`studio.cli`; nothing of
:mod:`studio` is imported), not the rig alone.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
import urllib.request
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sim.configs import ConfigError
from sim.host import HostWatch, describe
from sim.render_env import apply_render_defaults

TARGET_PERCENT = 5.0


@dataclass
class BenchIdleConfig:
    seconds: float = field(default=60.0, metadata={"help": "measured idle time (s)"})
    warmup_s: float = field(default=15.0, metadata={"help": "idle time before measuring (s)"})
    json: bool = field(default=False, metadata={"help": "print one JSON object as the last line"})

    def __post_init__(self) -> None:
        if not 5.0 <= self.seconds <= 3600.0:
            raise ConfigError(f"--seconds {self.seconds}: must be in 5..3600")
        if not 0.0 <= self.warmup_s <= 600.0:
            raise ConfigError(f"--warmup-s {self.warmup_s}: must be in 0..600")


def cpu_seconds(pid: int) -> float:
    """User + system CPU time of process ``pid`` (all threads), s."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    ticks = os.sysconf("SC_CLK_TCK")
    return (int(fields[11]) + int(fields[12])) / ticks  # utime, stime


def _free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@contextlib.contextmanager
def running_studio(folder: Path) -> Iterator[tuple[int, str, str]]:
    """``sts-studio serve`` on the twin on free loopback ports, data under ``folder``;
    yields (its pid, the API URL, the UI URL) once the API answers, stops it after."""
    api, ui = _free_port(), _free_port()
    env = dict(os.environ)
    apply_render_defaults(env)
    with open(folder / "serve.log", "wb") as log_file:
        proc = subprocess.Popen(
            [sys.executable, "-m", "studio.cli", "serve", "--data", str(folder / "data")]
            + ["--port", str(api), "--ui-port", str(ui)],
            stdout=log_file,
            stderr=subprocess.STDOUT,
            env=env,
            start_new_session=True,
        )
        url = f"http://127.0.0.1:{api}"
        try:
            deadline = time.monotonic() + 180
            while True:
                if proc.poll() is not None:
                    raise RuntimeError(
                        f"sts-studio serve exited with {proc.returncode}; see {log_file.name}"
                    )
                with contextlib.suppress(OSError):
                    urllib.request.urlopen(f"{url}/health", timeout=2).read()
                    break
                if time.monotonic() > deadline:
                    raise RuntimeError("sts-studio serve did not answer within 180 s")
                time.sleep(0.5)
            yield proc.pid, url, f"http://127.0.0.1:{ui}"
        finally:
            proc.terminate()
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()


def measure(cfg: BenchIdleConfig) -> dict[str, float]:
    folder = Path(tempfile.mkdtemp(prefix="bench-idle-"))
    try:
        with running_studio(folder) as (pid, _api, _ui):
            time.sleep(cfg.warmup_s)
            c0, t0 = cpu_seconds(pid), time.monotonic()
            load0 = os.getloadavg()[0]
            time.sleep(cfg.seconds)
            c1, t1 = cpu_seconds(pid), time.monotonic()
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    return {
        "cpu_percent_of_a_core": 100.0 * (c1 - c0) / (t1 - t0),
        "seconds": t1 - t0,
        "load_avg": load0,
        "target_percent": TARGET_PERCENT,
    }


def run(cfg: BenchIdleConfig) -> int:
    with HostWatch() as host:
        result: dict[str, Any] = dict(measure(cfg))
    result["machine"] = host.facts()
    print(
        f"idle studio: {result['cpu_percent_of_a_core']:.1f} % of a core over "
        f"{result['seconds']:.0f} s (target < {TARGET_PERCENT:.0f} %; load {result['load_avg']:.1f})"
    )
    print(describe(result["machine"]))
    if cfg.json:
        print(json.dumps(result))
    return 0
