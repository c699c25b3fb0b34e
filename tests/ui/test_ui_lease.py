"""Two browsers: one holds the control lease, the other watches and is refused."""

from __future__ import annotations

import pytest
from ui_helpers import click, shot, tab, wait_text, wait_until

pytestmark = pytest.mark.browser


def test_second_browser_cannot_command_motion(open_page, ui_studio):
    studio = ui_studio[0]
    first, second = open_page(), open_page()
    click(first, "Take control")
    wait_text(first, "You hold control")
    holder = wait_until(lambda: studio.rig.lease.info().holder, 10, "a lease holder")
    wait_text(second, f"control is held by {holder}")

    before = studio.rig.latest.task
    tab(second, "Teach")
    click(second, "Reset task")
    wait_text(second, "does not hold the control lease", timeout=10)
    click(second, "Take control")
    wait_text(second, "held by", timeout=10)
    shot(second, "lease-refused")
    assert studio.rig.lease.info().holder == holder
    second.wait_for_timeout(500)
    assert studio.rig.latest.task == before  # nothing moved

    tab(first, "Teach")
    click(first, "Reset task")
    wait_until(lambda: studio.rig.latest.task == "FlatHandleOpen", 15, "the first browser's reset")
