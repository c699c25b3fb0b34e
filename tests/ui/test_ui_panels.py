"""The page loads with every panel, and a screenshot of each is saved."""

from __future__ import annotations

import json

import pytest
from ui_helpers import ARTIFACTS, TABS, shot, tab, wait_text

pytestmark = pytest.mark.browser


def test_page_shows_live_view_and_every_panel(open_page, ui_studio):
    page = open_page()
    wait_text(page, "wrist camera")
    wait_text(page, "STS:")
    wait_text(page, "F~ and contact")
    wait_text(page, "Lease nobody")
    for name in TABS:
        assert page.get_by_role("tab", name=name).count() >= 1, f"no {name} tab"
    expected = {
        "Teach": "Scripted demo (virtual human)",
        "Replay": "MODE SWITCH",
        "Calibrate": "Run calibration",
        "Train": "Launch training",
        "Evaluate": "Launch evaluation",
        "Review": "Search (failed first)",
    }
    for name in TABS:
        tab(page, name)
        wait_text(page, expected[name], timeout=10)
        shot(page, f"panel-{name.lower()}")
    stats = ui_studio[1].app.tick_stats()
    (ARTIFACTS / "tick_stats.json").write_text(json.dumps(stats))
    assert stats["ticks"] > 0
