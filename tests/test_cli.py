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
