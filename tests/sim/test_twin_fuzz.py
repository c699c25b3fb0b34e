"""Fuzzing: random and adversarial actions on every task never crash the twin."""

from __future__ import annotations

import json

from sim.fuzz import STRATEGIES, FuzzResult, fuzz, fuzz_episode
from sim.tasks import TASKS
from sim.twin import Twin
from studio.cli import main


def test_every_task_survives_every_fuzz_strategy(twin: Twin):
    n = len(TASKS) * len(STRATEGIES)
    result = fuzz(n, steps=8, seed=100, twin=twin)
    assert result.crashes == [], result.crashes
    assert result.episodes == n and result.steps > 0.8 * n * 8
    assert result.refused > 0  # the garbage actions were refused, not stepped
    assert result.saturated_frames > 0  # the presses drove the gel to its bound


def test_a_crash_in_the_twin_is_caught_and_counted(twin: Twin, monkeypatch):
    from sim.env import StsEnv

    env = StsEnv("FlatHandleOpen", twin=twin)
    env.reset(seed=0)

    def broken(*_args, **_kwargs):
        raise ZeroDivisionError("a bug in the sensor model")

    monkeypatch.setattr(twin.sts.deformation_model, "solve", broken)
    result = FuzzResult()
    crash = fuzz_episode(env, 3, "press", 4, result)
    assert crash is not None and result.crashes == [crash]
    assert crash["error"].startswith("TwinFailure: render_sts failed: ZeroDivisionError")
    assert any("broken" in frame for frame in crash["where"])
    assert result.crashes_per_1000 == 1000.0


def test_bench_sim_fuzz_reports_crashes_per_thousand_as_json(capsys):
    assert main(["bench", "sim", "--fuzz", "2", "--fuzz-steps", "3", "--json"]) == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert out["episodes"] == 2 and out["crashes"] == 0
    assert out["crashes_per_1000_episodes"] == 0.0 and out["wall_s"] > 0
