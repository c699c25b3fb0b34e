"""Is a process still running? Used to tell interrupted work from live work.

On Linux a process is identified by pid plus its start time (from
``/proc/<pid>/stat``), so a reused pid is not mistaken for the original; a
zombie (killed, not yet reaped) counts as ended. Elsewhere a signal-0 probe.
"""

from __future__ import annotations

import os
from pathlib import Path

_HAS_PROC = Path("/proc/self/stat").exists()


def process_start(pid: int) -> str | None:
    """Start time of ``pid`` (clock ticks since boot), None if it is gone, a zombie, or unknown."""
    if not _HAS_PROC:
        return None
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    fields = stat[stat.rfind(")") + 2 :].split()  # after "pid (comm) "
    if fields[0] in ("Z", "X"):
        return None
    return fields[19]


def is_running(pid: int | None, start: str | None = None) -> bool:
    """True if ``pid`` runs (and, when ``start`` is given on Linux, is the same process)."""
    if pid is None or pid <= 0:
        return False
    if _HAS_PROC:
        now = process_start(pid)
        return now is not None and (start is None or now == start)
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True
