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


def test_a_sweep_gives_one_row_per_value_and_a_sensitivity_plot(tmp_path, capsys):
    plot = tmp_path / "hinge.png"
    code = main(
        ["experiment", "replay-fm", "--demos", "1", "--tasks", "GlassKnobClose", "--seed", "3"]
        + ["--sweep", "hinge_stiffness=3,9", "--plot", str(plot), "--json"]
    )
    assert code == 0
    out = capsys.readouterr().out.strip().splitlines()
    rows = [line for line in out if line.startswith("hinge_stiffness=")]
    assert [r.split()[0] for r in rows] == ["hinge_stiffness=3", "hinge_stiffness=9"]
    sweep = json.loads(out[-1])["sweep"]
    assert sweep["parameter"] == "hinge_stiffness" and sweep["nominal"] > 0
    assert [r["value"] for r in sweep["rows"]] == [3.0, 9.0]
    for row in sweep["rows"]:
        assert set(row["tasks"]["GlassKnobClose"]) >= {"fm_success", "nofm_success"}
    assert plot.read_bytes().startswith(b"\x89PNG") and sweep["plot"] == str(plot)


@pytest.mark.parametrize(
    ("sweep", "message"),
    [
        ("door_colour=1,2", "valid: hinge_stiffness, hinge_region"),
        ("hinge_stiffness", "PARAM=V1,V2"),
        ("hinge_stiffness=4,soft", "values must be numbers"),
    ],
)
def test_a_bad_sweep_is_refused_naming_what_is_valid(sweep, message, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["experiment", "replay-fm", "--sweep", sweep])
    assert exc.value.code == 2
    assert message in capsys.readouterr().err
