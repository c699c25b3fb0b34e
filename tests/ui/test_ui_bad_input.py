"""Bad input in a form shows an inline error and starts nothing (runs before the tests that
add datasets and jobs to the shared studio: it expects none)."""

from __future__ import annotations

import pytest
from ui_helpers import choose, click, fill, shot, tab, wait_text

from backend import store as st

pytestmark = pytest.mark.browser


def test_bad_form_input_is_refused_inline(open_page, ui_studio):
    studio = ui_studio[0]
    page = open_page()
    click(page, "Take control")
    wait_text(page, "You hold control")

    tab(page, "Calibrate")
    fill(page, "Presses", "-1")
    click(page, "Run calibration")
    wait_text(page, "Presses: -1 is below 1", timeout=10)
    assert studio.rig.program is None

    tab(page, "Teach")
    fill(page, "Seed", "-3")
    click(page, "Record")
    wait_text(page, "Seed: -3 is below 0", timeout=10)
    assert studio.rig.program is None

    tab(page, "Train")
    click(page, "Launch training")
    wait_text(page, "the store has no datasets", timeout=10)

    tab(page, "Evaluate")
    fill(page, "Episodes", "-2")
    click(page, "Launch evaluation")
    wait_text(page, "train a model first", timeout=10)
    shot(page, "form-error")

    # a dataset from a search that matches nothing is refused
    tab(page, "Review")
    choose(page, "Kind", "calibration")
    fill(page, "Dataset name", "nothing-here")
    click(page, "Save matches as a dataset")
    wait_text(page, "no episodes", timeout=10)
    assert st.list_datasets(studio.store) == []
    assert studio.rig.program is None
    assert st.list_jobs(studio.store).total == 0
