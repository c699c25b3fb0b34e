"""How many threads a job process may use, and at what scheduling priority it runs.

A training or evaluation job shares the machine with the studio it was launched from
(the rig thread renders, steps the twin and processes STS frames at 10 Hz; the UI and
the API serve browsers). Left to its defaults, torch starts one intra-op thread per core
and as many inter-op threads, OpenMP and BLAS their own pools, and each of them competes
with the rig at the same priority: on a 2-core machine the job then ran at a fifth of its
quiet speed beside a studio with one browser, because its threads kept being preempted in
the middle of synchronised parallel regions.

So the runner gives each job ``cores - reserved`` threads (at least 1; ``reserved`` is the
studio's share, one core by default) through the usual environment variables, which the
job process applies before torch starts its pools (:func:`apply_in_job`), and the job
lowers its own priority (``nice``, and Linux's ``SCHED_BATCH`` hint for CPU-bound work),
so that the rig and the UI win whenever they need a core and the job gets the rest.
"""

from __future__ import annotations

import contextlib
import logging
import os
from collections.abc import Mapping, MutableMapping

log = logging.getLogger(__name__)

#: environment variables the runner sets for a job process
THREADS_ENV = "STS_STUDIO_JOB_THREADS"
NICE_ENV = "STS_STUDIO_JOB_NICE"
#: the thread-pool sizes of the native libraries a job loads (torch reads OMP_NUM_THREADS)
POOL_ENVS = ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS", "NUMEXPR_NUM_THREADS")
DEFAULT_NICE = 10
DEFAULT_RESERVED_CORES = 1


def usable_cores() -> int:
    """Cores this process may run on (its CPU affinity), at least 1."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # not Linux
        return max(1, os.cpu_count() or 1)


def job_threads(cores: int | None = None, reserved: int = DEFAULT_RESERVED_CORES) -> int:
    """Threads for one job: the usable cores less the studio's ``reserved`` share, at least 1."""
    if reserved < 0:
        raise ValueError(f"reserved cores must be >= 0, got {reserved}")
    total = usable_cores() if cores is None else int(cores)
    return max(1, total - reserved)


def job_environment(
    base: Mapping[str, str], *, threads: int, nice: int = DEFAULT_NICE
) -> dict[str, str]:
    """``base`` with the job's thread counts and priority set (explicit user settings of
    the pool variables in ``base`` are kept: someone who set OMP_NUM_THREADS meant it)."""
    if threads < 1:
        raise ValueError(f"a job needs at least 1 thread, got {threads}")
    env = dict(base)
    for name in POOL_ENVS:
        env.setdefault(name, str(threads))
    env[THREADS_ENV] = env.get("OMP_NUM_THREADS", str(threads))
    env[NICE_ENV] = str(int(nice))
    return env


def apply_in_job(env: MutableMapping[str, str] | None = None) -> dict[str, int]:
    """In a job process: lower its priority as the runner asked; return what was applied.

    ``threads`` (0 when the runner set none) is for the job's torch set-up
    (:func:`models.devices.configure_threads`); the pool variables are already in the
    environment for the libraries that read them at load time.
    """
    env = os.environ if env is None else env
    applied = {"threads": int(env.get(THREADS_ENV, "0") or 0), "nice": 0}
    nice = int(env.get(NICE_ENV, "0") or 0)
    if nice > 0:
        try:
            current = os.nice(0)
            applied["nice"] = os.nice(nice - current) if current < nice else current
        except OSError as exc:  # pragma: no cover - lowering priority is always allowed
            log.warning("could not lower the job's priority: %s", exc)
        batch = getattr(os, "SCHED_BATCH", None)
        if batch is not None:
            with contextlib.suppress(OSError):
                os.sched_setscheduler(0, batch, os.sched_param(0))
    return applied
