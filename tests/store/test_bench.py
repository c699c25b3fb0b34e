"""``sts-studio bench store`` runs end to end (figures only; speed targets are not tested)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from studio.cli import main


def test_bench_store_prints_a_table_and_one_json_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code = main(
        ["bench", "store", "--steps", "3", "--repeats", "1", "--json", "--data", str(tmp_path)]
    )
    out = capsys.readouterr().out.strip().splitlines()
    assert code == 0
    assert any(line.startswith("record_ms_per_step") for line in out)
    figures = json.loads(out[-1])
    assert figures["steps"] == 3 and figures["record_ms_per_step"] > 0
    assert figures["read_episode_ms"] > 0 and "meets_targets" in figures
    # what the machine was like, to read the figures against another day's
    machine = figures["machine"]
    assert machine["cores"] >= 1 and 0 <= machine["busy_pct"] <= 100
    assert all(ms > 0 for ms in machine["reference_ms"])
    assert any(line.startswith("machine: ") and "reference workload" in line for line in out)
    assert list((tmp_path / "bench").iterdir()) == []  # scratch database removed


def test_bench_store_on_the_twins_frames_in_both_lossless_layouts(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """--frames twin records a scripted demo first and stores its frames; the zstd layout
    keeps them no larger than PNG (the twin's noisy frames: about 6 % smaller)."""
    sizes = {}
    for fmt in ("png", "zstd"):
        args = ["bench", "store", "--frames", "twin", "--sts-format", fmt, "--steps", "12"]
        assert main([*args, "--repeats", "1", "--json", "--data", str(tmp_path)]) == 0
        figures = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
        assert figures["config"]["frames"] == "twin" and figures["steps"] == 12
        sizes[fmt] = figures["sts_frame_bytes"]
    assert 20_000 < sizes["zstd"] < sizes["png"]
    assert list((tmp_path / "bench").iterdir()) == []


def test_bench_store_rejects_bad_options(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["bench", "store", "--steps", "0"])
    assert exc.value.code == 2
    assert "--steps 0: must be in 1..10000" in capsys.readouterr().err
