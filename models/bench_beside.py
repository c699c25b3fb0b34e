"""``sts-studio bench train --beside-studio``: does training keep its speed beside the studio?

A researcher starts training from the browser, so a training job runs beside the studio
that launched it (the rig at 10 Hz, the UI, a browser watching). This bench times the
same training profile in job processes, each started with the thread counts and the
priority the job runner gives a job (:mod:`backend.jobs.resources`):

- ``quiet`` blocks: nothing else of ours runs;
- ``beside`` blocks: ``sts-studio serve`` runs on the twin (real time) with one headless
  Chromium showing its UI, i.e. the cameras rendered and streamed at 10 Hz.

Blocks run in the order quiet, beside, beside, quiet, so that a drift of the machine's
other load over the run weighs on both conditions alike; each condition's figure is the
median of its blocks. While the beside blocks run, the studio's tick (``tick_ms`` of its
snapshots, the rig's whole period of work) is sampled through its HTTP API.
Targets (issue 16): ``beside / quiet >= 0.7`` samples/s, the studio's tick p95 < 50 ms.
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import statistics
import subprocess
import sys
import tempfile
import threading
import urllib.request
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from backend.idle_bench import running_studio
from backend.jobs.resources import job_environment, job_threads
from sim.configs import ConfigError

log = logging.getLogger(__name__)

CHROMIUM = "/usr/bin/chromium"
ORDER = ("quiet", "beside", "beside", "quiet")
TARGET_RATIO = 0.7
TARGET_TICK_MS = 50.0


def run_block(profile: str, steps: int) -> dict[str, Any]:
    """One timed block in a job-like child process; its JSON result."""
    env = job_environment(os.environ, threads=job_threads())
    out = subprocess.run(
        [sys.executable, "-m", "models.bench_block", profile, str(steps)],
        env=env,
        capture_output=True,
        text=True,
        check=False,
        timeout=1800,
    )
    if out.returncode != 0:
        raise RuntimeError(f"training block failed ({out.returncode}): {out.stderr[-2000:]}")
    return dict(json.loads(out.stdout.strip().splitlines()[-1]))


@contextlib.contextmanager
def watching_browser(ui_url: str) -> Iterator[None]:
    """One headless Chromium showing the studio's UI (its tab watches the cameras)."""
    try:
        from playwright.sync_api import sync_playwright
    except ImportError as exc:
        raise ConfigError(
            "--beside-studio needs Playwright (pip install playwright) and Chromium"
        ) from exc
    if not Path(CHROMIUM).exists():
        raise ConfigError(f"--beside-studio needs {CHROMIUM} (apt-get install chromium)")
    with sync_playwright() as pw:
        browser = pw.chromium.launch(
            executable_path=CHROMIUM, args=["--headless", "--no-sandbox", "--disable-gpu"]
        )
        try:
            page = browser.new_page(viewport={"width": 1280, "height": 800})
            page.goto(ui_url, wait_until="load", timeout=120_000)
            page.wait_for_timeout(3000)  # the viser client connects and builds the panels
            yield
        finally:
            browser.close()


class TickSampler:
    """Samples the studio's ``tick_ms`` (GET /rig/state) twice a second, in a thread."""

    def __init__(self, api_url: str) -> None:
        self.url = f"{api_url}/rig/state"
        self.ticks: list[float] = []
        self._seen: set[int] = set()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, daemon=True, name="tick-sampler")

    def _loop(self) -> None:
        while not self._stop.wait(0.5):
            with contextlib.suppress(OSError, ValueError):
                snap = json.loads(urllib.request.urlopen(self.url, timeout=5).read())
                if snap["seq"] not in self._seen:
                    self._seen.add(snap["seq"])
                    self.ticks.append(float(snap["tick_ms"]))

    def __enter__(self) -> TickSampler:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join(timeout=10)


def measure_beside(profile: str, steps: int) -> dict[str, Any]:
    """Run the blocks (see the module docstring); return the figures."""
    blocks: list[dict[str, Any]] = []
    ticks: list[float] = []
    with tempfile.TemporaryDirectory(prefix="bench-beside-") as tmp:
        i = 0
        while i < len(ORDER):
            if ORDER[i] == "quiet":
                blocks.append(
                    {"condition": "quiet", "load": os.getloadavg()[0], **run_block(profile, steps)}
                )
                i += 1
                continue
            with running_studio(Path(tmp)) as (_pid, api, ui):
                with watching_browser(ui), TickSampler(api) as sampler:
                    while i < len(ORDER) and ORDER[i] == "beside":
                        blocks.append(
                            {
                                "condition": "beside",
                                "load": os.getloadavg()[0],
                                **run_block(profile, steps),
                            }
                        )
                        i += 1
                ticks.extend(sampler.ticks)
    rate = {
        c: statistics.median(b["samples_per_s"] for b in blocks if b["condition"] == c)
        for c in ("quiet", "beside")
    }
    ratio = rate["beside"] / rate["quiet"]
    tick = sorted(ticks)
    tick_p95 = tick[int(0.95 * (len(tick) - 1))] if tick else float("nan")
    return {
        "profile": profile,
        "steps_per_block": steps,
        "threads": blocks[0].get("threads"),
        "quiet_samples_per_s": rate["quiet"],
        "beside_samples_per_s": rate["beside"],
        "ratio": ratio,
        "studio_tick_ms_median": statistics.median(tick) if tick else float("nan"),
        "studio_tick_ms_p95": tick_p95,
        "tick_samples": len(tick),
        "blocks": blocks,
        "meets_targets": ratio >= TARGET_RATIO and tick_p95 < TARGET_TICK_MS,
    }


def print_beside(result: dict[str, Any]) -> None:
    print(
        f"training beside the studio: {result['profile']}, {result['steps_per_block']} steps a "
        f"block, {result['threads']} job threads"
    )
    for b in result["blocks"]:
        print(f"  {b['condition']:<7} {b['samples_per_s']:>8.1f} samples/s  (load {b['load']:.1f})")
    print(
        f"quiet {result['quiet_samples_per_s']:.1f}, beside {result['beside_samples_per_s']:.1f} "
        f"samples/s: ratio {result['ratio']:.2f} (target >= {TARGET_RATIO})"
    )
    print(
        f"studio tick {result['studio_tick_ms_median']:.1f} ms median, "
        f"{result['studio_tick_ms_p95']:.1f} ms p95 over {result['tick_samples']} samples "
        f"(target p95 < {TARGET_TICK_MS:.0f})"
    )
    print(f"meets targets: {'yes' if result['meets_targets'] else 'NO'}")
