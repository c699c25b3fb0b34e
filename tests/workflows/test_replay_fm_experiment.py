"""``sts-studio experiment replay-fm`` end to end on the twin (one demo, one task)."""

from __future__ import annotations

import json

import pytest

from studio.cli import main


def test_replay_fm_prints_the_table_and_one_json_object_last(tmp_path, capsys):
    code = main(
        ["experiment", "replay-fm", "--demos", "1", "--tasks", "GlassKnobOpen", "--seed", "3"]
        + ["--data", str(tmp_path), "--json"]
    )
    assert code == 0
    out = capsys.readouterr().out.strip().splitlines()
    assert out[0].startswith("GlassKnobOpen") and "FM success" in out[0]
    result = json.loads(out[-1])
    row = result["tasks"]["GlassKnobOpen"]
    for key in ("fm_success", "nofm_success", "fm_force_error", "nofm_force_error"):
        assert key in row
    assert row["fm_success"] == 1.0
    assert row["fm_force_error"] < 0.2 < row["nofm_force_error"]
    # the twin's true normal force tells sensing error from actuation error
    assert row["fm_true_force_error"] < row["nofm_true_force_error"]
    assert result["calibration_r2"]["z"] >= 0.95
    assert (tmp_path / "studio.db").exists()  # --data keeps the episodes


def test_replay_fm_refuses_an_unknown_task_with_the_valid_ones(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["experiment", "replay-fm", "--tasks", "GlassKnobSmash"])
    assert exc.value.code == 2
    assert "valid tasks: FlatHandleOpen" in capsys.readouterr().err
