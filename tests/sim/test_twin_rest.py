"""An idle twin rests: once nothing moves and nothing was commanded, a period skips the
physics (only the clock moves), and any command wakes it."""

from __future__ import annotations

import numpy as np

from sim.twin import Twin


def _periods(twin: Twin, n: int) -> None:
    for _ in range(n):
        twin.step_control()


def test_an_idle_twin_rests_and_a_command_wakes_it(twin: Twin):
    twin.reset("GlassKnobOpen", 2)
    assert twin.may_rest is False  # env, evaluation and tests step the physics always
    twin.may_rest = True
    try:
        _rested(twin)
    finally:
        twin.may_rest = False


def _rested(twin: Twin) -> None:
    _periods(twin, 40)  # settles (4 s), then rests
    assert twin.rested_periods > 0
    pos, quat = twin.tool_pose()
    qpos, t, steps, rested = (
        twin.data.qpos.copy(),
        twin.data.time,
        twin.step_count,
        twin.rested_periods,
    )
    _periods(twin, 10)
    assert twin.rested_periods == rested + 10  # nothing moved: every period rested
    assert np.array_equal(twin.data.qpos, qpos)
    assert twin.step_count == steps + 10  # the clock and the step count go on
    assert np.isclose(twin.data.time, t + 10 / twin.config.control_hz)
    # a command wakes it: the arm moves to the new carrot
    twin.set_desired_pose(pos + np.array([0.0, 0.0, 0.02]), quat)
    _periods(twin, 20)
    assert twin.tool_pose()[0][2] - pos[2] > 0.015
    assert twin.rested_periods < rested + 30
