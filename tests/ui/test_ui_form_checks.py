"""The form validators behind the inline errors (no browser needed)."""

from __future__ import annotations

import pytest

from sim.tasks import TASKS
from studio.ui import forms


def test_unknown_task_names_the_valid_ones():
    with pytest.raises(forms.FormError) as err:
        forms.task_name("FlatHandleOpn")
    assert all(name in str(err.value) for name in TASKS)
    assert forms.task_name("GlassKnobClose") == "GlassKnobClose"


@pytest.mark.parametrize("value", [-1, -0.5, 2.5, float("nan"), "x", None])
def test_counts_must_be_whole_and_large_enough(value):
    with pytest.raises(forms.FormError):
        forms.whole_number("Episodes", value, 1)


@pytest.mark.parametrize(
    ("typed", "why"),
    [
        ("2.5", "not a whole number"),
        ("abc", "not a number"),
        ("1e9", "not a whole number written in digits"),
        ("-1", "below 0"),
        ("1001", "above 1000"),
        ("inf", "not a whole number"),
        ("", "not a number"),
    ],
)
def test_typed_integers_are_refused_with_the_valid_range_not_rounded(typed, why):
    with pytest.raises(forms.FormError) as err:
        forms.whole_number("Seed", typed, 0, 1000)
    assert why in str(err.value) and "valid: whole numbers 0 to 1000" in str(err.value)
    assert forms.whole_number("Seed", " 17 ", 0, 1000) == 17


def test_seed_lists():
    assert forms.number_list("Seeds", "0, 1,2") == [0, 1, 2]
    for bad in ("", " , ", "1,-2", "a"):
        with pytest.raises(forms.FormError):
            forms.number_list("Seeds", bad)


def test_dropdown_ids():
    assert forms.option_id("Raw demo", "#12 FlatHandleOpen seed 0", "teach one") == 12
    with pytest.raises(forms.FormError, match="teach one"):
        forms.option_id("Raw demo", "(no raw demos yet: teach one)", "teach one")
