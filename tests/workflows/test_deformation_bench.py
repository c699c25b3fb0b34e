"""``sts-studio bench deformation``: the twin's marker motion per task, against real footage."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from backend.workflows.deformation_bench import BenchDeformationConfig, targets
from sim.configs import ConfigError

ROOT = Path(__file__).resolve().parents[2]


def _cli(tmp_path: Path, *args: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, MUJOCO_GL="egl", STS_STUDIO_LOG="WARNING", STS_STUDIO_DATA=str(tmp_path))
    return subprocess.run(
        [sys.executable, "-m", "studio.cli", "bench", "deformation", *args],
        cwd=ROOT, env=env, capture_output=True, text=True, timeout=300,
    )  # fmt: skip


@pytest.mark.parametrize(("optics", "markers"), [("narrow", 200), ("real-matched", 150)])
def test_a_demo_per_optics_gives_the_real_sensors_figures_beside_the_twins(
    tmp_path, optics, markers
):
    out = _cli(
        tmp_path, "--tasks", "GlassKnobOpen", "--demos", "1", "--sts-optics", optics, "--json"
    )
    assert out.returncode == 0, out.stderr
    lines = out.stdout.strip().splitlines()
    assert lines[0].startswith(f"STS optics {optics!r}")
    assert any(line.startswith("real STS") for line in lines)
    result = json.loads(lines[-1])
    assert result["sts_optics"] == optics and list(result["tasks"]) == ["GlassKnobOpen"]
    row = result["tasks"]["GlassKnobOpen"]
    assert row["demos"] == 1 and row["failed"] == 0
    assert row["markers"] == [markers, markers]
    # the knob is pulled: its markers move, and the tracked shear follows the true shear
    assert row["p95_pitch"][0] > 0.1 and row["max_pitch"][0] >= row["p95_pitch"][0]
    # beside them, the simulator's own dot motion in the same frames
    assert row["true_p95_pitch"][0] > 0.1 and row["true_max_pitch"][0] >= row["true_p95_pitch"][0]
    assert row["shear_corr"][0] > 0.8 and row["shear_corr"][1] > 0.8
    # the STS contact flag comes within a step of the true first touch, never before it
    assert 0 <= row["flag_lag"][0] <= row["flag_lag"][1] <= 1 and row["flag_early"] == 0
    # 200 markers is more than 20 % over the real sensor's 135-139; 150 is within it
    assert row["in_band"]["markers"] is (markers == 150)
    assert not (tmp_path / "bench").exists() or not any((tmp_path / "bench").iterdir())


def test_bad_options_say_what_is_valid(tmp_path):
    out = _cli(tmp_path, "--tasks", "GlassKnob")
    assert out.returncode == 2 and "valid: FlatHandleOpen" in out.stderr
    with pytest.raises(ConfigError, match=r"1\.\.20"):
        BenchDeformationConfig(demos=0)


def test_targets_are_the_real_sensors_bands():
    row = {"p95_pitch": [0.3, 0.6], "max_pitch": [0.5, 0.9], "markers": [150, 150]}
    row["pitch_px"] = [8.5, 8.5]
    assert targets(row) == dict.fromkeys(("p95_pitch", "max_pitch", "markers", "pitch_px"), True)
    row = {"p95_pitch": [0.3, 1.1], "max_pitch": [0.5, 1.2], "markers": [200, 200]}
    row["pitch_px"] = [9.7, 9.7]
    assert targets(row) == dict.fromkeys(("p95_pitch", "max_pitch", "markers", "pitch_px"), False)
    assert targets({k: None for k in row})["p95_pitch"] is None
