"""``sts-studio store info`` and ``store purge`` on a real store file."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from store_helpers import on_disk, three_in_a_dataset

from backend import store as st
from studio.cli import main


def test_the_store_commands_list_then_purge_then_shrink(
    store_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    with st.Store.open(store_path) as store:
        keep, gone, _ = three_in_a_dataset(store)
        st.delete_episode(store, episode_id=gone, reason="bad grasp")
    data = str(store_path.parent)
    (store_path.parent / "exports" / "a").mkdir(parents=True)
    (store_path.parent / "exports" / "a" / "steps.csv").write_bytes(b"x" * 250_000)
    assert main(["store", "info", "--data", data, "--json"]) == 0
    out = capsys.readouterr().out
    assert "1 deleted episodes still hold" in out and "raw         deleted" in out
    assert "beside it in the data folder: exports 0.2 MB" in out
    info = json.loads(out.splitlines()[-1])
    assert info["data_folder"]["exports"] == 250_000 and info["purgeable"] == 1
    assert main(["store", "purge", "--data", data]) == 0  # lists only
    out = capsys.readouterr().out
    assert f"episode {gone:>5} raw" in out and "bad grasp" in out and "(in datasets three)" in out
    assert "nothing removed: add --yes" in out
    with st.Store.open(store_path) as store:
        assert st.get_episode(store, episode_id=gone).purged_at is None
    before = on_disk(store_path)
    assert main(["store", "purge", "--data", data, "--yes", "--vacuum", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out.splitlines()[-1])
    assert summary["purged"] == [gone] and summary["vacuum"]["file_bytes_after"] < before
    assert on_disk(store_path) < before
    for bad, says in (
        (["--episodes", str(keep), "--yes"], f"episode {keep} is complete, not deleted"),
        (["--vacuum"], "give --yes with it"),
        (["--older-than-days", "-2"], "must be 0 or more"),
    ):
        with pytest.raises(SystemExit) as exit_:
            main(["store", "purge", "--data", data, *bad])
        assert exit_.value.code == 2 and says in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["store", "info", "--data", str(store_path.parent / "nope")])
    assert "no studio store in" in capsys.readouterr().err


def test_store_backup_writes_a_copy_once(
    store_path: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    with st.Store.open(store_path) as store:
        three_in_a_dataset(store)
    target = tmp_path / "backup.db"
    assert main(["store", "backup", str(target), "--data", str(store_path.parent), "--json"]) == 0
    out = capsys.readouterr().out
    assert f"backed up 3 episodes to {target}" in out
    assert json.loads(out.splitlines()[-1])["file_bytes"] == target.stat().st_size
    with pytest.raises(SystemExit) as exit_:
        main(["store", "backup", str(target), "--data", str(store_path.parent)])
    assert exit_.value.code == 2 and "already exists" in capsys.readouterr().err
    # without a file: into the data folder's backups, where the browser lists them
    assert main(["store", "backup", "--data", str(store_path.parent)]) == 0
    (made,) = st.list_backups(store_path.parent)
    assert made.name.startswith("studio-") and made.name in capsys.readouterr().out
