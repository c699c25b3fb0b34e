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

    fill(page, "Presses", "3")
    fill(page, "Twist sets", "5000")
    click(page, "Run calibration")
    wait_text(page, "Twist sets: 5000 is above 10; valid: whole numbers 1 to 10", timeout=10)
    assert studio.rig.program is None
    fill(page, "Twist sets", "2")

    # typed exactly, refused exactly: nothing is rounded, clamped or replaced
    tab(page, "Teach")
    resets = studio.rig.latest.resets
    for typed, why in (
        ("2.5", "'2.5' is not a whole number"),
        ("abc", "'abc' is not a number"),
        ("1e9", "'1e9' is not a whole number written in digits"),
        ("-1", "-1 is below 0"),
        ("3000000000", "3000000000 is above 2147483647"),
    ):
        fill(page, "Seed", typed)
        click(page, "Record")
        wait_text(page, f"Seed: {why}", timeout=10)
        wait_text(page, "valid: whole numbers 0 to 2147483647", timeout=10)
        click(page, "Reset task")
        wait_text(page, f"Seed: {why}", timeout=10)
        assert studio.rig.program is None
    assert studio.rig.latest.resets == resets  # no reset ran either
    shot(page, "form-error-seed")
    fill(page, "Seed", "0")

    tab(page, "Train")
    for typed in ("2.5", "abc", "-1"):
        fill(page, "Steps (0 = profile)", typed)
        click(page, "Launch training")
        wait_text(page, "valid: whole numbers 0 to 1000000", timeout=10)
    fill(page, "Steps (0 = profile)", "0")
    click(page, "Launch training")
    wait_text(page, "the store has no datasets yet; make one in the Review tab", timeout=10)

    tab(page, "Evaluate")
    fill(page, "Episodes", "-2")
    click(page, "Launch evaluation")
    wait_text(page, "Episodes: -2 is below 1; valid: whole numbers 1 to 1000", timeout=10)
    fill(page, "Episodes", "10")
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
