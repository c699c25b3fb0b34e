"""The twin's uncertain physics as one table: nominal = what the twin runs with, draws
within the ranges and reproducible, applied values change the running model."""

from __future__ import annotations

import pytest

from sim import physics_domain as pd
from sim.configs import ConfigError
from sim.twin import Twin, TwinConfig


@pytest.fixture(scope="module")
def twin():
    t = Twin(TwinConfig(render=False))
    yield t
    t.close()


def test_the_nominal_values_are_what_a_fresh_twin_runs_with(twin):
    assert pd.current(twin) == pytest.approx(pd.nominal())
    for p in pd.PHYSICS.values():
        assert p.low <= p.nominal <= p.high, p.name
        assert p.source and p.unit


def test_draws_stay_in_range_and_repeat_with_their_seeds():
    a, b = pd.draw(7, 3), pd.draw(7, 3)
    assert a == b and a != pd.draw(7, 4) and a != pd.draw(8, 3)
    for name, v in a.items():
        assert pd.PHYSICS[name].low <= v <= pd.PHYSICS[name].high


def test_applied_values_reach_the_model_and_the_hinge_spring(twin):
    drawn = pd.draw_and_apply(twin, 5, 0)
    try:
        assert drawn is not None and drawn["seed"] == 5
        assert pd.current(twin) == pytest.approx(drawn["values"])
        assert twin.doors.spring.stiffness == pytest.approx(drawn["values"]["hinge_stiffness"])
        assert pd.draw_and_apply(twin, None, 0) is None  # off: nothing changes
        assert pd.current(twin) == pytest.approx(drawn["values"])
    finally:
        pd.apply(twin, pd.nominal())


def test_unknown_names_and_bad_values_are_refused_naming_the_valid_ones(twin):
    with pytest.raises(ConfigError, match="valid: hinge_stiffness, hinge_region"):
        pd.apply(twin, {"door_colour": 1.0})
    with pytest.raises(ConfigError, match="hinge_damping must be a finite number > 0"):
        pd.apply(twin, {"hinge_stiffness": 9.0, "hinge_damping": -1.0})
    assert twin.doors.spring.stiffness == pd.nominal()["hinge_stiffness"]  # nothing set
