"""The operator's verdict from the browser: Stop with a verdict ends a demo, keeps it, and
the twin's own check is recorded beside the operator's override."""

from __future__ import annotations

import dataclasses

import pytest
from ui_helpers import click, shot, tab, wait_text, wait_until

from backend import store as st

pytestmark = pytest.mark.browser


def test_stop_failure_keeps_the_demo_with_the_operators_verdict(open_page, ui_studio):
    studio = ui_studio[0]
    rig, store = studio.rig, studio.store
    page = open_page()
    click(page, "Take control")
    wait_text(page, "You hold control")
    speed = rig.config.speed
    rig.config = dataclasses.replace(rig.config, speed=1.0)  # a 6 s demo: time to press
    try:
        tab(page, "Teach")
        click(page, "Scripted demo (virtual human)")
        wait_until(lambda: rig.latest.recording is not None, 60, "the recording to start")
        wait_until(lambda: (rig.latest.recording or {}).get("steps", 0) >= 5, 60, "5 steps")
        click(page, "Stop: failure")
        wait_until(lambda: rig.program is None, 60, "the demo to end")
    finally:
        rig.config = dataclasses.replace(rig.config, speed=speed)
    ep = st.list_episodes(store, kind="raw", limit=1).items[0]
    assert ep.status == "complete" and ep.step_count >= 5
    assert ep.outcome == "failure" and ep.failure_reason == "the operator judged it failed"
    assert "operator verdict: failure" in ep.notes and "by ui-" in ep.notes
    wait_text(page, f"Raw demo {ep.id}", timeout=30)
    shot(page, "teach-stop-failure")
