"""Fixtures of the browser tests: a real studio (twin rig, SQLite file) with the viser UI
on a free loopback port, and headless Chromium driven through Playwright.

The studio runs in this process (as ``sts-studio serve`` assembles it: Studio + the UI
service) so tests can look in its store; the rig runs in real time at 6x speed (or as fast as it can), so a
scripted demo or a replay takes a few seconds and the operator (the test) can still
press Mode switch during one. Screenshots go to ``test-artifacts/ui/``.
"""

from __future__ import annotations

import contextlib
import os
import socket
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent
for p in (ROOT, HERE):
    if str(p) not in sys.path:
        sys.path.insert(0, str(p))

CHROMIUM = "/usr/bin/chromium"
# launched through a wrapper that runs it niced (see the file)
CHROMIUM_LAUNCHER = HERE / "chromium-niced"
CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-dev-shm-usage",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]
ARTIFACTS = ROOT / "test-artifacts" / "ui"


def _missing() -> str | None:
    if not Path(CHROMIUM).exists():
        return f"{CHROMIUM} is not installed (apt-get install chromium)"
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "playwright for Python is not installed (pip install playwright)"
    return None


def pytest_collection_modifyitems(config, items):
    reason = _missing()
    if reason is None:
        return
    skip = pytest.mark.skip(reason=f"browser tests need Chromium and Playwright: {reason}")
    for item in items:
        if "browser" in item.keywords:
            item.add_marker(skip)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


# Module scope, not session: a fresh studio and browser per test file, so what one file
# leaves behind (viser sessions, renderer processes, jobs, a wedged page) cannot slow or
# stall the next. A full run at session scope was seen at a load average of 70-80 with
# five renderers busy while the lease tests, 83 s on their own, ran for over 15 minutes.
@pytest.fixture(scope="module")
def ui_studio(tmp_path_factory):
    """(studio, ui service) started once per browser test file."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    from backend.assembly import Studio, StudioSettings
    from backend.rig.rig import RigConfig
    from studio.ui.service import UiService

    settings = StudioSettings(
        data_dir=tmp_path_factory.mktemp("studio-data"),
        robot="twin",
        robot_options={"render": True},
        rig=RigConfig(realtime=True, speed=6.0, lease_ttl_s=5.0),
    )
    try:  # the real job launchers (subprocesses), as sts-studio serve offers them
        from studio.job_checks import JOB_LAUNCHERS
    except ImportError:
        JOB_LAUNCHERS = {}
    studio = Studio(settings, job_launchers=JOB_LAUNCHERS).start()
    service = UiService(studio, "127.0.0.1", _free_port())
    studio.add_service(service)
    yield studio, service
    studio.stop()


@pytest.fixture(scope="module")
def chromium():
    from playwright.sync_api import sync_playwright

    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=str(CHROMIUM_LAUNCHER), args=CHROMIUM_ARGS)
        yield browser
        browser.close()


@pytest.fixture
def open_page(chromium, ui_studio):
    """``open_page()`` -> a new browser context's page on the UI, loaded (one per call:
    each is its own viser client, like a second browser)."""
    from ui_helpers import load

    contexts = []

    def make():
        ctx = chromium.new_context(viewport={"width": 1200, "height": 800})
        ctx.set_default_timeout(120_000)  # actions on a loaded 2-core machine are slow
        contexts.append(ctx)
        page = ctx.new_page()
        load(page, ui_studio[1].url)
        return page

    yield make
    for ctx in contexts:
        ctx.close()
    with contextlib.suppress(Exception):  # leave the next test a free lease
        ui_studio[0].rig.lease.revoke("the test ended")
