"""``sts-studio bench sensor``: a readable table and one JSON object on the last line."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _cli(*args: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, MUJOCO_GL="egl", STS_STUDIO_LOG="WARNING")
    return subprocess.run(
        [sys.executable, "-m", "studio.cli", *args],
        cwd=ROOT, env=env, capture_output=True, text=True, timeout=300,
    )  # fmt: skip


def test_bench_sensor_prints_table_and_json():
    out = _cli(
        "bench", "sensor", "--presses", "1", "--shear-sets", "1", "--twist-sets", "1",
        "--settle-steps", "2", "--visual-frames", "3", "--json",
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    lines = out.stdout.strip().splitlines()
    assert any(line.startswith("tactile_ms") for line in lines)
    result = json.loads(lines[-1])
    for key in ("visual_ms", "tactile_ms", "processing_ms", "visual_moving_ms"):
        assert result[key] > 0
    # a tactile frame as the rig meets it is its render and its processing
    assert result["tactile_frame_ms"] > result["processing_ms"]
    assert result["frames"]["visual_moving"] == 3
    assert set(result["r2"]) == {"normal", "shear_x", "shear_y", "torque"}
    assert result["r2"]["shear_x"] > 0.9 and result["r2"]["shear_y"] > 0.9
    assert result["saturated_frames"] == 0  # calibration-sized sweeps stay in the linear gel


def test_bench_sensor_refuses_bad_options_with_exit_2():
    out = _cli("bench", "sensor", "--presses", "0")
    assert out.returncode == 2
    assert "--presses must be 1 to 20, got 0" in out.stderr
    out = _cli("bench", "sensor", "--twist-sets", "11")
    assert out.returncode == 2 and "1 to 10" in out.stderr
