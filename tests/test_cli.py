"""The ``sts-studio`` command line itself: what a mistyped command gets told."""

from __future__ import annotations

import pytest

from studio.cli import main


def test_a_mistyped_command_is_named_with_what_was_meant(
    capsys: pytest.CaptureFixture[str],
) -> None:
    for typed, shown, meant in (
        (["store", "purg", "--yes"], "store purg", "'store purge'"),
        (["trian", "--demos", "3"], "trian", "'train'"),
        (["bench", "sensr"], "bench sensr", "'bench sensor'"),
    ):
        assert main(typed) == 2
        err = capsys.readouterr().err
        assert err.startswith(f"sts-studio: unknown command {shown!r}; did you mean {meant}?")
        assert "commands:" in err  # then the list
    assert main(["xyzzy", "--yes"]) == 2
    assert "unknown command 'xyzzy'\n" in capsys.readouterr().err


def test_a_command_group_alone_lists_its_commands(capsys: pytest.CaptureFixture[str]) -> None:
    for typed in (["bench"], ["store", "--yes"]):
        assert main(typed) == 2
        err = capsys.readouterr().err
        assert err.startswith(f"sts-studio: {typed[0]!r} needs one of: ")
        assert "did you mean" not in err  # no guess at one of them
    assert main(["bench"]) == 2
    err = capsys.readouterr().err
    assert "codecs, deformation, idle, rig, sensor, sim, store, train, ui" in err
    assert "  bench sensor  " in err and "  train  " not in err  # only the group's rows
    assert main(["store", "purg"]) == 2  # a typo inside a group lists the group
    err = capsys.readouterr().err
    assert "did you mean 'store purge'?" in err and "  store backup  " in err
    assert "  bench sensor  " not in err
    assert main(["bench", "--help"]) == 0  # asked for: the group's list, no error
    out = capsys.readouterr().out
    assert "  bench sensor  " in out and "  store info  " not in out


def test_a_store_the_command_cannot_use_is_an_error_line_not_a_traceback(
    tmp_path, capsys: pytest.CaptureFixture[str]
) -> None:
    import sqlite3

    conn = sqlite3.connect(tmp_path / "studio.db")
    conn.execute("PRAGMA user_version = 99")  # written by a newer studio
    conn.commit()
    conn.close()
    assert main(["store", "info", "--data", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert err.startswith("sts-studio store info: store ") and "upgrade sts-studio" in err
    assert "Traceback" not in err
