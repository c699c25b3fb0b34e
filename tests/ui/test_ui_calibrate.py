"""Calibrate from the UI: run with a progress bar, look at the per-axis fits, accept."""

from __future__ import annotations

import pytest
from ui_helpers import click, fill, shot, tab, wait_text, wait_until

from backend import store as st

pytestmark = [pytest.mark.browser, pytest.mark.slow]


def test_calibrate_run_shows_fits_and_accept_activates(open_page, ui_studio):
    studio = ui_studio[0]
    page = open_page()
    click(page, "Take control")
    wait_text(page, "You hold control")
    tab(page, "Calibrate")
    for label in ("Presses", "Shear sets", "Twist sets"):
        fill(page, label, "1")
    click(page, "Run calibration")
    wait_until(lambda: studio.rig.program is not None, 10, "the calibration program")
    wait_text(page, "Done: look at the fits", timeout=120)
    wait_text(page, "Scatter and fit per axis", timeout=5)
    assert page.locator("img").filter(visible=True).count() >= 3  # live views + fit plots
    shot(page, "calibrate-fits")
    click(page, "Accept (make active)")
    wait_text(page, "accepted and active", timeout=10)
    active = st.active_calibration(studio.store)
    assert active is not None and active.plot_names
