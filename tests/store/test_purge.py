"""Purging deleted episodes gives their disk back and nothing else changes."""

from __future__ import annotations

import os
import sqlite3
from datetime import UTC, datetime, timedelta
from pathlib import Path

import numpy as np
import pytest
from store_helpers import (
    insert_frame,
    insert_step,
    old_store_file,
    on_disk,
    record,
    three_in_a_dataset,
)

from backend import store as st
from backend.store.images import encode


def test_a_purged_episode_frees_its_disk_and_keeps_its_row(
    store: st.Store, store_path: Path
) -> None:
    keep, gone, deleted = three_in_a_dataset(store)
    kept_before = st.get_steps(store, episode_id=keep, images=True)
    replay = record(store, steps=4, kind="replay", parent_id=gone).id
    st.annotate_episode(store, episode_id=gone, labels=["bad-grasp"], notes="slipped")
    st.delete_episode(store, episode_id=gone, reason="bad grasp")
    st.delete_episode(store, episode_id=deleted, reason="kept in the bin")
    usage = st.store_usage(store)
    assert usage.purgeable == 2 and usage.reusable_bytes == 0

    (c,) = st.purge_candidates(store, episode_ids=[gone])
    assert (c.steps, c.frames, c.datasets) == (12, 24, ["three"]) and c.frame_bytes > 0
    assert c.children == 1  # the replay recorded from it
    done = st.purge_episodes(store, episode_ids=[gone])
    assert (done.purged, done.steps, done.frames) == ([gone], 12, 24)
    assert done.reusable_bytes >= c.frame_bytes  # the freed pages, reused by new recordings

    ep = st.get_episode(store, episode_id=gone)
    assert ep.status == "deleted" and ep.purged_at is not None and ep.deleted_at is not None
    assert (ep.labels, ep.notes, ep.step_count) == (["bad-grasp"], "slipped", 12)
    with pytest.raises(st.EpisodePurged, match=f"episode {gone} was purged"):
        st.get_steps(store, episode_id=gone)
    with pytest.raises(st.EpisodePurged):
        st.get_frame(store, episode_id=gone, index=0, camera="sts")
    with pytest.raises(st.EpisodePurged):
        st.frame_index(store, episode_id=gone)
    with pytest.raises(st.Conflict, match="cannot be restored"):
        st.restore_episode(store, episode_id=gone)
    with pytest.raises(st.Conflict, match="already purged"):
        st.purge_episodes(store, episode_ids=[gone])

    # the others are untouched; the one only deleted can still be restored whole
    kept_after = st.get_steps(store, episode_id=keep, images=True)
    assert [s.to_dict() for s in kept_after] == [s.to_dict() for s in kept_before]
    for a, b in zip(kept_after, kept_before, strict=True):
        assert all(np.array_equal(a.images[k], b.images[k]) for k in ("wrist", "sts"))
    assert len(st.get_steps(store, episode_id=replay, images=True)) == 4  # its own frames
    assert st.get_episode(store, episode_id=replay).parent_id == gone
    st.restore_episode(store, episode_id=deleted)
    assert len(st.get_steps(store, episode_id=deleted, images=True)) == 12
    assert st.get_dataset(store, name="three").episode_ids == [keep, gone, deleted]
    assert st.resolve_dataset(store, name="three") == [keep, deleted]

    before = on_disk(store_path)
    result = st.vacuum(store)
    assert result.file_bytes_before == before
    assert result.file_bytes_after == on_disk(store_path) < before - c.frame_bytes // 2
    assert st.store_usage(store).reusable_bytes == 0


def test_only_deleted_episodes_are_purged_and_a_bad_id_purges_none(store: st.Store) -> None:
    complete, deleted, _ = three_in_a_dataset(store)
    st.delete_episode(store, episode_id=deleted, reason="dup")
    with pytest.raises(st.Conflict, match=f"episode {complete} is complete, not deleted"):
        st.purge_episodes(store, episode_ids=[deleted, complete])
    with pytest.raises(st.NotFound):
        st.purge_episodes(store, episode_ids=[deleted, 999])
    assert st.get_episode(store, episode_id=deleted).purged_at is None
    assert len(st.get_steps(store, episode_id=deleted)) == 12
    with pytest.raises(st.InvalidValue, match="older_than_days"):
        st.purge_candidates(store, older_than_days=-1)


def test_the_file_refuses_to_lose_steps_of_an_episode_not_purged(store: st.Store) -> None:
    complete, deleted, _ = three_in_a_dataset(store)
    st.delete_episode(store, episode_id=deleted, reason="dup")
    db = store.db
    for table in ("steps", "frames"):
        for episode in (complete, deleted):
            with pytest.raises(sqlite3.IntegrityError, match="never deleted"):
                db.execute(f"DELETE FROM {table} WHERE episode_id = ?", (episode,))
    with pytest.raises(sqlite3.IntegrityError, match="only a deleted episode can be purged"):
        db.execute("UPDATE episodes SET purged_at = 'now' WHERE id = ?", (complete,))
    st.purge_episodes(store, episode_ids=[deleted])
    with pytest.raises(sqlite3.IntegrityError, match="cannot be restored"):
        db.execute("UPDATE episodes SET status = 'complete' WHERE id = ?", (deleted,))
    with pytest.raises(sqlite3.IntegrityError, match="only once"):
        db.execute("UPDATE episodes SET purged_at = NULL WHERE id = ?", (deleted,))


def test_older_than_picks_by_deletion_time(store: st.Store) -> None:
    a, b, _ = three_in_a_dataset(store)
    st.delete_episode(store, episode_id=a, reason="old")
    st.delete_episode(store, episode_id=b, reason="old too")
    assert st.purge_candidates(store, older_than_days=1) == []
    later = datetime.now(UTC) + timedelta(days=2)
    assert [c.id for c in st.purge_candidates(store, older_than_days=1, now=later)] == [a, b]
    assert [c.id for c in st.purge_candidates(store)] == [a, b]


def test_vacuum_waits_for_no_recording_and_for_room_to_copy(
    store: st.Store, store_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import shutil

    from backend.store import maintenance

    three_in_a_dataset(store)
    before = on_disk(store_path)
    usage = shutil.disk_usage(store_path.parent)
    monkeypatch.setattr(maintenance.shutil, "disk_usage", lambda _p: usage._replace(free=1000))
    with pytest.raises(st.Conflict, match=r"vacuum needs about .* MB free in .* 0 MB are free"):
        st.vacuum(store)
    assert on_disk(store_path) == before
    monkeypatch.undo()
    ep = st.begin_episode(store, kind="raw", task="FlatHandleOpen")
    with pytest.raises(st.Conflict, match=f"episode {ep.id} is recording"):
        st.vacuum(store)


def test_an_episode_deleted_before_schema_6_can_be_purged(store_path: Path) -> None:
    conn, db = old_store_file(store_path, 5)
    insert_step(db, 0)
    insert_frame(db, 0, "zstd", encode(np.zeros((120, 212, 3), np.uint8), "zstd").data)
    db.execute(
        "UPDATE episodes SET status = 'deleted', deleted_reason = 'old', step_count = 1,"
        " ended_at = created_at WHERE id = 1"
    )
    conn.close()
    with st.Store.open(store_path) as store:
        assert store.schema_version == st.SCHEMA_VERSION
        ep = st.get_episode(store, episode_id=1)
        assert ep.deleted_at is None and ep.purged_at is None
        assert st.purge_candidates(store, older_than_days=0) == []  # no deletion time
        done = st.purge_episodes(store, episode_ids=[1])
        assert (done.steps, done.frames) == (1, 1)


def test_a_backup_is_a_whole_copy_taken_while_recording(store: st.Store, tmp_path: Path) -> None:
    done = three_in_a_dataset(store)
    live = st.begin_episode(store, kind="raw", task="FlatHandleOpen")
    st.append_step(
        store, episode_id=live.id, t=0.0, measured_pose=[0.5, 0, 0.3, 1, 0, 0, 0],
        desired_pose=[0.5, 0, 0.3, 1, 0, 0, 0], sts_mode="tactile",
    )  # fmt: skip
    target = tmp_path / "backups" / "studio.db"
    target.parent.mkdir()
    result = st.backup(store, target)
    assert result.episodes == 4 and result.file_bytes == target.stat().st_size
    assert not list(target.parent.glob(".*partial"))
    with st.Store.open(target) as copy:  # a recording caught mid-way reads as aborted
        caught = st.get_episode(copy, episode_id=live.id)
        assert caught.status == "aborted" and "backed up" in (caught.abort_reason or "")
        assert len(st.get_steps(copy, episode_id=live.id)) == 1
        assert st.get_dataset(copy, name="three").episode_ids == done
        for i in done:
            a = st.get_steps(store, episode_id=i, images=True)
            b = st.get_steps(copy, episode_id=i, images=True)
            assert [s.to_dict() for s in a] == [s.to_dict() for s in b]
            pairs = zip(a, b, strict=True)
            assert all(np.array_equal(x.images["sts"], y.images["sts"]) for x, y in pairs)
    assert st.get_episode(store, episode_id=live.id).status == "recording"  # untouched
    with pytest.raises(st.Conflict, match="already exists"):
        st.backup(store, target)
    with pytest.raises(st.Conflict, match="is the store itself"):
        st.backup(store, store.path)
    with pytest.raises(st.InvalidValue, match="does not exist"):
        st.backup(store, tmp_path / "nowhere" / "x.db")


def test_backups_in_the_data_folder_are_named_by_time_and_listed_newest_first(
    store: st.Store, tmp_path: Path
) -> None:
    from studio.ui.store_disk import summary

    data = tmp_path / "lab"
    data.mkdir()
    assert st.list_backups(data) == []
    three_in_a_dataset(store)
    first = st.backup_to_data_folder(store, data, "before-upgrade")
    assert Path(first.path) == data / "backups" / "before-upgrade.db"
    stamped = st.backup_to_data_folder(store, data)  # no name: the time
    assert Path(stamped.path).name.startswith("studio-20")
    os.utime(first.path, (1e9, 1e9))  # the named one is the older
    listed = st.list_backups(data)
    assert [b.name for b in listed] == [Path(stamped.path).stem, "before-upgrade"]
    assert listed[0].file_bytes == stamped.file_bytes and listed[1].modified.startswith("2001")
    for bad in ("../x", "", "a/b", ".hidden", "x" * 65):
        with pytest.raises(st.InvalidValue, match="letters, digits"):
            st.backup_to_data_folder(store, data, bad)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    (data / "backups").rename(tmp_path / "old-backups")
    (data / "backups").symlink_to(elsewhere)  # a link out of the data folder
    with pytest.raises(st.InvalidValue, match="leaves the data folder"):
        st.backup_to_data_folder(store, data, "x")
    assert list(elsewhere.iterdir()) == []

    # the Review tab's line about it
    text = summary(st.store_usage(store), {"jobs": 2_000_000}, listed)
    assert "3 episodes" in text and "jobs 2.0 MB" in text
    assert "2 backups in `backups/`" in text and f"newest `{listed[0].name}`" in text
    st.delete_episode(store, episode_id=1, reason="bad start")
    text = summary(st.store_usage(store), {}, [])
    assert "deleted but not purged: 1 episode, " in text and "no backups yet" in text
