"""The file itself: WAL and pragmas, migrations from older files, refusing newer ones."""

from __future__ import annotations

import sqlite3
from pathlib import Path

import pytest
import sqlite_utils
from store_helpers import insert_step, old_store_file

from backend import store as st
from backend.store import schema


def test_file_is_wal_with_foreign_keys_and_current_schema(store: st.Store) -> None:
    db = store.db
    assert db.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    assert db.execute("PRAGMA foreign_keys").fetchone()[0] == 1
    assert db.execute("PRAGMA synchronous").fetchone()[0] == 1  # NORMAL
    assert db.execute("PRAGMA busy_timeout").fetchone()[0] == 10_000
    assert store.schema_version == st.SCHEMA_VERSION
    assert {"episodes", "steps", "frames", "calibrations", "datasets", "jobs", "models"} <= set(
        db.table_names()
    )
    with pytest.raises(sqlite3.IntegrityError):  # foreign keys really are enforced
        db.execute(
            "INSERT INTO episodes (kind, task, created_at, parent_id) VALUES ('raw', 't', 'now', 999)"
        )


def test_an_older_file_is_migrated_and_keeps_its_episodes(store_path: Path) -> None:
    store_path.parent.mkdir(parents=True)
    conn = sqlite3.connect(store_path, isolation_level=None)
    old = sqlite_utils.Database(conn)
    schema.migrate(old, path=store_path, upto=1)  # what a version-1 studio wrote
    old.execute(
        "INSERT INTO episodes (kind, task, status, created_at, step_count)"
        " VALUES ('raw', 'FlatHandleOpen', 'complete', '2026-01-01T00:00:00Z', 0)"
    )
    old.execute(
        "INSERT INTO episodes (kind, task, status, created_at) VALUES ('raw', 'GlassKnobOpen',"
        " 'recording', '2026-01-01T00:01:00Z')"
    )
    assert schema.user_version(old) == 1
    conn.close()

    with st.Store.open(store_path) as store:
        assert store.schema_version == st.SCHEMA_VERSION
        assert st.get_episode(store, episode_id=1).status == "complete"
        # A v1 file has no recorder identity: its recording episode was interrupted.
        interrupted = st.get_episode(store, episode_id=2)
        assert interrupted.status == "aborted" and interrupted.abort_reason == st.INTERRUPTED
        columns = store.db["episodes"].columns_dict
        assert "recorder_pid" in columns
        assert store.integrity_check() == "ok"


def test_steps_recorded_before_schema_4_read_without_an_sts_reference(store_path: Path) -> None:
    conn, old = old_store_file(store_path, 3)
    insert_step(old)
    old.execute("UPDATE episodes SET status = 'complete', step_count = 1 WHERE id = 1")
    conn.close()
    with st.Store.open(store_path) as store:
        (step,) = st.get_steps(store, episode_id=1)
        assert step.sts_reference is None and step.sts_mode == "tactile"


def test_a_newer_file_is_refused_untouched(store_path: Path) -> None:
    st.Store.open(store_path).close()
    conn = sqlite3.connect(store_path)
    conn.execute(f"PRAGMA user_version = {st.SCHEMA_VERSION + 5}")
    conn.close()
    with pytest.raises(
        st.SchemaTooNew, match=r"newer than this studio supports .*upgrade sts-studio"
    ):
        st.Store.open(store_path)
    conn = sqlite3.connect(store_path)
    assert conn.execute("PRAGMA user_version").fetchone()[0] == st.SCHEMA_VERSION + 5
    conn.close()


def test_a_file_that_is_not_a_database_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "studio.db"
    path.write_bytes(b"this is a text file, not SQLite" * 100)
    with pytest.raises(st.SchemaError, match="not a usable SQLite database"):
        st.Store.open(path)


def test_bad_open_options_name_what_is_valid(tmp_path: Path) -> None:
    with pytest.raises(st.InvalidValue, match="'jpeg', 'png'"):
        st.Store.open(tmp_path / "a.db", wrist_format="gif")  # type: ignore[arg-type]
    with pytest.raises(st.InvalidValue, match=r"1\.\.100"):
        st.Store.open(tmp_path / "a.db", wrist_jpeg_quality=0)


def test_a_closed_store_says_so(store_path: Path) -> None:
    store = st.Store.open(store_path)
    store.close()
    with pytest.raises(st.StoreClosed, match="is closed"):
        st.list_episodes(store)
