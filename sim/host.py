"""What the machine was like while a benchmark ran, so that its figures can be read
against another day's or another machine's.

The benchmarks report wall-clock medians, and on a shared machine those move with the
host: on the 2-core development machine the same unchanged code measured 1.5-2x
slower on one day than on another, with a load average under 1 and 1-5 % steal time.
A load average alone does not tell those days apart, so every benchmark also times a
fixed reference workload (pure Python and small numpy operations, one thread, the mix
of the per-frame code) at its start and end. It is context, not a normaliser: there it
read 3.7-9 ms, even within one minute (slower after an idle pause), so compare two
runs' figures only where their reference times agree.

Usage::

    with HostWatch() as host:
        ...  # the benchmark
    figures["machine"] = host.facts()
"""

from __future__ import annotations

import os
import platform
import statistics
import time
from typing import Any

import numpy as np

#: how a reference-workload time reads (the benchmarks print it beside their figures)
REFERENCE_NOTE = "reference workload, ms (lower is faster; compare runs by it)"


def reference_ms(repeats: int = 15) -> float:
    """Median ms of a fixed single-threaded workload: a pure-Python loop and the small
    whole-array numpy operations the per-frame code is made of (4-9 ms on the 2-core
    development machine)."""
    rows = np.random.default_rng(0).integers(0, 256, (120, 636), dtype=np.uint8)
    out = np.empty_like(rows)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        acc = 0
        for i in range(60_000):
            acc += (i * i) % 7
        a, b = rows.copy(), out
        for _ in range(8):
            k = 1
            while k < a.shape[0]:
                b[:k] = a[:k]
                np.add(a[k:], a[:-k], out=b[k:])
                a, b = b, a
                k *= 2
        float(np.sqrt(a.astype(np.float32)).sum())
        times.append((time.perf_counter() - t0) * 1000)
    return round(statistics.median(times), 3)


def _cpu_times() -> list[int] | None:
    try:
        with open("/proc/stat") as f:
            fields = f.readline().split()
    except OSError:
        return None
    return [int(x) for x in fields[1:]] if fields and fields[0] == "cpu" else None


def cpu_model() -> str:
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


class HostWatch:
    """Times the reference workload on entry and exit and reads the kernel's CPU
    counters over the run (busy and steal shares of all cores; Linux only)."""

    def __init__(self, *, repeats: int = 15) -> None:
        self.repeats = repeats
        self.before: float | None = None
        self.after: float | None = None
        self._t0: list[int] | None = None
        self._t1: list[int] | None = None

    def __enter__(self) -> HostWatch:
        self.before = reference_ms(self.repeats)
        self._t0 = _cpu_times()
        return self

    def __exit__(self, *exc: object) -> None:
        self._t1 = _cpu_times()
        self.after = reference_ms(self.repeats)

    def facts(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "cores": os.cpu_count(),
            "cpu": cpu_model(),
            "load_avg": round(os.getloadavg()[0], 2),
            "reference_ms": [self.before, self.after],
        }
        if self._t0 is not None and self._t1 is not None:
            d = [b - a for a, b in zip(self._t0, self._t1, strict=False)]
            total = sum(d[:8]) or 1  # user nice system idle iowait irq softirq steal
            idle = d[3] + d[4]
            out["busy_pct"] = round(100 * (total - idle) / total, 1)
            out["steal_pct"] = round(100 * d[7] / total, 1) if len(d) > 7 else None
        return out


def describe(facts: dict[str, Any]) -> str:
    """One line for a benchmark's table."""
    ref = facts.get("reference_ms") or [None, None]
    refs = " / ".join(f"{r:.2f}" for r in ref if r is not None)
    line = f"machine: {facts['cores']} cores ({facts['cpu']}), load {facts['load_avg']:.2f}"
    if facts.get("steal_pct") is not None:
        line += f", busy {facts['busy_pct']:.0f} %, steal {facts['steal_pct']:.1f} %"
    return line + f"; {REFERENCE_NOTE} at start / end: {refs}"
