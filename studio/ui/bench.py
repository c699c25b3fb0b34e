"""``sts-studio bench ui`` (row to add to studio/commands.py): the UI's update cost per tick.

Starts a studio (the twin, rendering, real time at 10 Hz) with the viser UI on a free
loopback port, connects ``--browsers`` headless Chromium tabs (when /usr/bin/chromium and
Playwright are installed; 0 measures the server with nobody watching), runs the scripted
teaching demo so images, the wrench plot and the 3-D arm all change every tick, and
reports the server-side UI update time per 10 Hz tick (ms: mean, p95, max; the loop's
whole tick: live panel, 3-D arm, every tab's panels, inside ``server.atomic()``), the
UI tick rate, and the rig's overruns. Target: ui_tick_ms_p95 <= 50. The scratch data
folder is removed afterwards.
"""

from __future__ import annotations

import json
import shutil
import socket
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

from sim.configs import ConfigError

TARGETS = {"ui_tick_ms_p95": ("<=", 50.0), "ui_hz": (">=", 9.0)}
CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--no-first-run"]


@dataclass
class BenchUiConfig:
    seconds: float = field(default=10.0, metadata={"help": "how long to measure (s)"})
    browsers: int = field(default=2, metadata={"help": "headless Chromium tabs watching (0-4)"})
    data: Path | None = field(
        default=None, metadata={"help": "where the scratch data folder goes (default: /tmp)"}
    )
    json: bool = field(default=False, metadata={"help": "print one JSON object as the last line"})

    def __post_init__(self) -> None:
        if not 2 <= self.seconds <= 60:
            raise ConfigError(f"--seconds {self.seconds}: must be in 2..60")
        if not 0 <= self.browsers <= 4:
            raise ConfigError(f"--browsers {self.browsers}: must be in 0..4")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _browsers_available() -> bool:
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return False
    return Path(CHROMIUM).exists()


def measure(config: BenchUiConfig) -> dict[str, object]:
    from contextlib import ExitStack

    from backend.assembly import Studio, StudioSettings
    from backend.workflows.teach import scripted_teach_program
    from studio.ui.service import UiService

    scratch = Path(tempfile.mkdtemp(prefix="bench-ui-", dir=config.data))
    browsers = config.browsers if _browsers_available() else 0
    try:
        with Studio(StudioSettings(data_dir=scratch)) as studio, ExitStack() as stack:
            service = UiService(studio, "127.0.0.1", _free_port())
            studio.add_service(service)
            app = service.app
            assert app is not None and studio.rig is not None
            if browsers:
                from playwright.sync_api import sync_playwright

                pw = stack.enter_context(sync_playwright())
                chromium = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
                stack.callback(chromium.close)
                for _ in range(browsers):
                    page = chromium.new_page(viewport={"width": 1200, "height": 800})
                    page.goto(service.url)
                    page.get_by_role("button", name="Take control").first.wait_for(timeout=60_000)
            rig = studio.rig
            token = rig.lease.acquire("bench").token
            handle = rig.run_program(
                scripted_teach_program, "FlatHandleOpen", 0, token=token, name="teach"
            )
            overruns0, ticks0 = rig.overruns, app.ticks
            app._times.clear()
            t0 = time.monotonic()
            while time.monotonic() - t0 < config.seconds:
                rig.lease.renew(token)
                time.sleep(0.2)
            elapsed = time.monotonic() - t0
            stats = app.tick_stats()
            ui_ticks = app.ticks - ticks0
            handle.cancel("bench over")
            figures: dict[str, object] = {
                "browsers": len(app.sessions),
                "ui_tick_ms_mean": round(stats["mean_ms"], 2),
                "ui_tick_ms_p95": round(stats["p95_ms"], 2),
                "ui_tick_ms_max": round(stats["max_ms"], 2),
                "ui_hz": round(ui_ticks / elapsed, 2),
                "rig_overruns": rig.overruns - overruns0,
            }
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    figures["meets_targets"] = all(
        (figures[k] >= v) if op == ">=" else (figures[k] <= v)  # type: ignore[operator]
        for k, (op, v) in TARGETS.items()
    )
    return figures


def run(config: BenchUiConfig) -> int:
    figures = measure(config)
    print(f"{'figure':<18}{'value':>10}  target")
    for k, val in figures.items():
        op, target = TARGETS.get(k, ("", None))
        print(f"{k:<18}{val!s:>10}  {op + ' ' + str(target) if target is not None else ''}")
    if config.json:
        print(json.dumps(figures))
    return 0
