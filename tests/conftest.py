"""Shared test set-up: the checkout on sys.path, software EGL for MuJoCo and one torch thread per test process."""

from __future__ import annotations

import faulthandler
import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:  # ``tests.fakes`` etc. import however pytest is started
    sys.path.insert(0, str(ROOT))

from sim.render_env import apply_render_defaults  # noqa: E402

apply_render_defaults()
os.environ.setdefault("STS_STUDIO_LOG", "WARNING")

try:  # keep torch from oversubscribing the 2 cores of CI
    import torch

    torch.set_num_threads(1)
except ImportError:  # pragma: no cover
    pass


# --- a stall watchdog -----------------------------------------------------------------
# pytest-timeout (600 s, signal method) fails a test that runs too long and goes on; it
# cannot help when the process hangs where Python never regains control (a C call holding
# the GIL, a teardown after the timeout has fired). Then CI would sit silent until it is
# killed. faulthandler's C-level watchdog thread needs no GIL: re-armed as each test
# starts, it prints every thread's stack and exits the run if one test (set-up, call and
# teardown together) takes longer than STS_TEST_STALL_S seconds (default 900).
_STALL_S = float(os.environ.get("STS_TEST_STALL_S", "900"))
_stall_fd: list[int] = []  # a copy of the terminal's stderr, made before tests capture fd 2


def pytest_configure(config):
    if _STALL_S > 0 and not _stall_fd:
        _stall_fd.append(os.dup(sys.stderr.fileno()))


def pytest_runtest_logstart(nodeid, location):
    if _stall_fd:
        faulthandler.dump_traceback_later(_STALL_S, exit=True, file=_stall_fd[0])


def pytest_sessionfinish(session, exitstatus):
    faulthandler.cancel_dump_traceback_later()
