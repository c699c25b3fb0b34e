"""The store file: its usage, purging soft-deleted episodes, VACUUM, backups.

Deleting an episode (:func:`backend.store.episodes.delete_episode`) only hides it: its
steps and frames stay in the file, so a mistake can be undone. A lab that records for
months needs that space back. Purging a deleted episode removes its steps and frames
for good and keeps its row, marked ``purged_at`` (datasets, replays' parents and
models still name it; it cannot be restored). SQLite keeps freed pages inside the file
and reuses them for the next recordings; :func:`vacuum` rewrites the file to hand them
back to the file system.

A purge takes one transaction per episode, so a crash or kill in the middle leaves
every episode either whole or purged.
"""

from __future__ import annotations

import logging
import re
import shutil
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime, timedelta
from pathlib import Path
from typing import Any

from backend.datadir import resolve_inside
from backend.store import values as v
from backend.store.database import Store
from backend.store.episodes import require_episode
from backend.store.errors import Conflict, InvalidValue

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class PurgeCandidate:
    """A deleted episode that a purge would remove, with what it holds."""

    id: int
    kind: str
    task: str
    deleted_reason: str | None
    deleted_at: str | None
    steps: int
    frames: int
    frame_bytes: int
    #: datasets whose frozen list names it (they already leave it out: it is deleted)
    datasets: list[str] = field(default_factory=list)
    #: episodes recorded from it (replays of a raw demo) that are not deleted: they keep
    #: their own frames, but it can no longer be replayed again (``variants``)
    children: int = 0


@dataclass(frozen=True)
class PurgeResult:
    purged: list[int]
    steps: int
    frames: int
    frame_bytes: int
    #: bytes inside the file that new recordings will reuse (SQLite's free pages), after
    reusable_bytes: int
    file_bytes: int


@dataclass(frozen=True)
class StoreUsage:
    """What the store file holds (``sts-studio store info``, ``GET /store``)."""

    path: str
    file_bytes: int
    wal_bytes: int
    #: free pages inside the file, reused by new recordings before the file grows
    reusable_bytes: int
    #: per kind and status: episodes, steps, frames, frame bytes
    episodes: list[dict[str, Any]]
    #: deleted episodes that still hold their steps and frames (what a purge frees)
    purgeable: int
    purgeable_bytes: int
    purged: int


def _file_sizes(store: Store) -> tuple[int, int]:
    path = Path(store.path)
    wal = path.with_name(path.name + "-wal")
    size = path.stat().st_size if path.exists() else 0
    return size, wal.stat().st_size if wal.exists() else 0


def _free_bytes(store: Store) -> int:
    db = store.db
    pages = int(db.execute("PRAGMA freelist_count").fetchone()[0])
    return pages * int(db.execute("PRAGMA page_size").fetchone()[0])


def store_usage(store: Store) -> StoreUsage:
    db = store.db
    with db.atomic():
        frames = {
            (r[0], r[1]): (int(r[2]), int(r[3] or 0))
            for r in db.execute(
                "SELECT e.kind, e.status, count(f.id), sum(length(f.data)) FROM frames f"
                " JOIN episodes e ON e.id = f.episode_id GROUP BY e.kind, e.status"
            )
        }
        rows = db.execute(
            "SELECT kind, status, count(*), sum(CASE WHEN purged_at IS NULL THEN step_count"
            " ELSE 0 END), sum(purged_at IS NOT NULL)"
            " FROM episodes GROUP BY kind, status ORDER BY kind, status"
        ).fetchall()
        purgeable = db.execute(
            "SELECT count(*) FROM episodes WHERE status = 'deleted' AND purged_at IS NULL"
        ).fetchone()[0]
        free = _free_bytes(store)
    episodes = []
    for kind, status, n, steps, purged in rows:
        count, size = frames.get((kind, status), (0, 0))
        episodes.append(
            {
                "kind": kind,
                "status": status,
                "episodes": int(n),
                "purged": int(purged or 0),
                "steps": int(steps or 0),
                "frames": count,
                "frame_bytes": size,
            }
        )
    size, wal = _file_sizes(store)
    deleted_bytes = sum(e["frame_bytes"] for e in episodes if e["status"] == "deleted")
    return StoreUsage(
        path=str(store.path),
        file_bytes=size,
        wal_bytes=wal,
        reusable_bytes=free,
        episodes=episodes,
        purgeable=int(purgeable),
        purgeable_bytes=deleted_bytes,
        purged=sum(e["purged"] for e in episodes),
    )


def purge_candidates(
    store: Store,
    *,
    episode_ids: Sequence[int] | None = None,
    older_than_days: float | None = None,
    now: datetime | None = None,
) -> list[PurgeCandidate]:
    """The deleted, not yet purged episodes a purge would remove, oldest first.

    episode_ids: exactly these (each must be deleted and not purged: NotFound or
    Conflict names the first that is not); None: every deleted episode.
    older_than_days: only those deleted at least this long ago (episodes deleted before
    schema 6 have no deletion time and are left out then; name them to purge them).
    """
    if older_than_days is not None and (
        isinstance(older_than_days, bool) or not float(older_than_days) >= 0
    ):
        raise InvalidValue("older_than_days", f"{older_than_days!r} must be 0 or more days")
    db = store.db
    with db.atomic():
        found: dict[int, str | None] = {}  # id -> deleted_at
        if episode_ids is None:
            for i, at in db.execute(
                "SELECT id, deleted_at FROM episodes WHERE status = 'deleted'"
                " AND purged_at IS NULL ORDER BY id"
            ):
                found[int(i)] = at
        else:
            for raw in episode_ids:
                row = require_episode(db, raw)
                if row["purged_at"] is not None:
                    raise Conflict(f"episode {raw} is already purged (on {row['purged_at']})")
                if row["status"] != "deleted":
                    raise Conflict(
                        f"episode {raw} is {row['status']}, not deleted; only deleted episodes "
                        "can be purged: delete it first, with a reason"
                    )
                found[int(row["id"])] = row["deleted_at"]
        ids = list(found)
        if older_than_days is not None:
            cutoff = (now or datetime.now(UTC)) - timedelta(days=float(older_than_days))
            stamp = cutoff.strftime("%Y-%m-%dT%H:%M:%S.%fZ")  # as values.now_iso writes
            ids = [i for i in ids if (at := found[i]) is not None and at <= stamp]
        return [_candidate(db, i) for i in ids]


def _candidate(db: Any, episode_id: int) -> PurgeCandidate:
    row = require_episode(db, episode_id)
    frames, size = db.execute(
        "SELECT count(*), sum(length(data)) FROM frames WHERE episode_id = ?", (episode_id,)
    ).fetchone()
    steps = db.execute("SELECT count(*) FROM steps WHERE episode_id = ?", (episode_id,)).fetchone()
    datasets = [
        r[0]
        for r in db.execute(
            "SELECT name FROM datasets WHERE EXISTS"
            " (SELECT 1 FROM json_each(datasets.episode_ids) WHERE value = ?) ORDER BY name",
            (episode_id,),
        )
    ]
    (children,) = db.execute(
        "SELECT count(*) FROM episodes WHERE parent_id = ? AND status != 'deleted'",
        (episode_id,),
    ).fetchone()
    return PurgeCandidate(
        id=episode_id,
        kind=row["kind"],
        task=row["task"],
        deleted_reason=row["deleted_reason"],
        deleted_at=row["deleted_at"],
        steps=int(steps[0]),
        frames=int(frames),
        frame_bytes=int(size or 0),
        datasets=datasets,
        children=int(children),
    )


def purge_episodes(store: Store, *, episode_ids: Sequence[int]) -> PurgeResult:
    """Remove the steps and frames of these deleted episodes, one transaction each; the
    rows stay, marked purged. Checks them all first (:func:`purge_candidates`), so a bad
    id purges nothing."""
    todo = purge_candidates(store, episode_ids=list(episode_ids))
    steps = frames = size = 0
    done: list[int] = []
    for c in todo:
        with store.write() as db:
            # the triggers let steps and frames go only once the episode is marked purged,
            # and only a deleted episode can be marked
            db.execute(
                "UPDATE episodes SET purged_at = ? WHERE id = ? AND status = 'deleted'",
                (v.now_iso(), c.id),
            )
            frames += db.execute("DELETE FROM frames WHERE episode_id = ?", (c.id,)).rowcount
            steps += db.execute("DELETE FROM steps WHERE episode_id = ?", (c.id,)).rowcount
        size += c.frame_bytes
        done.append(c.id)
        log.info("episode %d purged: %d steps, %d frames", c.id, c.steps, c.frames)
    file_bytes, _wal = _file_sizes(store)
    return PurgeResult(done, steps, frames, size, _free_bytes(store), file_bytes)


@dataclass(frozen=True)
class VacuumResult:
    """The store's size on disk (the file and its WAL) before and after."""

    file_bytes_before: int
    file_bytes_after: int
    seconds: float


def vacuum(store: Store) -> VacuumResult:
    """Rewrite the store file without its free pages (SQLite's VACUUM) and give the
    space back to the file system.

    Refused (Conflict) while an episode is recording, since the copy holds the store's
    write lock throughout, and when the disk lacks room for the copy SQLite makes (about
    the size of the live data, in the temporary folder, then again through the WAL)."""
    db = store.db
    recording = [
        int(r[0]) for r in db.execute("SELECT id FROM episodes WHERE status = 'recording'")
    ]
    if recording:
        raise Conflict(
            f"episode {recording[0]} is recording; vacuum when no episode is recording "
            "(it holds the store's write lock while it copies the file)"
        )
    before, wal = _file_sizes(store)
    live = max(0, before - _free_bytes(store))
    # the copy goes to the temporary folder, then back through the WAL beside the store:
    # twice the live data where both are on one file system
    need: dict[int, int] = {}  # file system -> bytes
    where: dict[int, Path] = {}
    for folder in (Path(store.path).resolve().parent, Path(tempfile.gettempdir()).resolve()):
        dev = folder.stat().st_dev
        where.setdefault(dev, folder)
        need[dev] = need.get(dev, 0) + live
    for dev, needed in need.items():
        free = shutil.disk_usage(where[dev]).free
        if free < needed:
            raise Conflict(
                f"vacuum needs about {needed / 1e6:.0f} MB free in {where[dev]} to copy the "
                f"store; {free / 1e6:.0f} MB are free (the freed pages are reused by new "
                "recordings meanwhile)"
            )
    t0 = time.perf_counter()
    db.execute("VACUUM")
    db.execute("PRAGMA wal_checkpoint(TRUNCATE)")
    seconds = time.perf_counter() - t0
    after, wal_after = _file_sizes(store)
    log.info("store vacuumed: %d -> %d bytes in %.1f s", before + wal, after + wal_after, seconds)
    return VacuumResult(before + wal, after + wal_after, seconds)


#: the abort reason, in a backup, of an episode that was recording when it was taken
BACKED_UP_RECORDING = "still recording when the store was backed up"


@dataclass(frozen=True)
class BackupResult:
    path: str
    file_bytes: int
    episodes: int
    seconds: float


def backup(store: Store, target: Path | str) -> BackupResult:
    """A consistent, compact copy of the whole store at ``target`` while the studio runs.

    SQLite's ``VACUUM INTO`` reads one snapshot (recordings go on meanwhile; an episode
    recording at that moment is copied as far as it had got, and marked aborted in the
    copy, :data:`BACKED_UP_RECORDING`) and leaves out the free pages. The copy is written beside the
    target and renamed once SQLite's quick check passes on it, so ``target`` is either
    absent or whole. Refuses (Conflict) a target that exists or the store file itself.
    Copying ``studio.db`` with ``cp`` instead can tear: the WAL beside it holds the latest
    pages."""
    import sqlite3

    target = Path(target).expanduser().resolve()
    if target == Path(store.path).resolve():
        raise Conflict(f"{target} is the store itself; back it up to another file")
    if target.exists():
        raise Conflict(f"{target} already exists; choose another name (a backup never overwrites)")
    if not target.parent.is_dir():
        raise InvalidValue("target", f"folder {target.parent} does not exist")
    partial = target.with_name(f".{target.name}.partial")
    partial.unlink(missing_ok=True)
    t0 = time.perf_counter()
    try:
        store.db.execute("VACUUM INTO ?", (str(partial),))
        check = sqlite3.connect(partial, isolation_level=None)
        try:
            ok = check.execute("PRAGMA quick_check").fetchone()[0]
            (episodes,) = check.execute("SELECT count(*) FROM episodes").fetchone()
            # in the copy, an episode that was recording ends where the snapshot did
            check.execute(
                "UPDATE episodes SET status = 'aborted', abort_reason = ?, ended_at = ?"
                " WHERE status = 'recording'",
                (BACKED_UP_RECORDING, v.now_iso()),
            )
        finally:
            check.close()
        if ok != "ok":
            raise Conflict(f"the copy failed SQLite's check ({ok}); nothing was written")
        partial.rename(target)
    except BaseException:
        partial.unlink(missing_ok=True)
        raise
    seconds = time.perf_counter() - t0
    log.info("store backed up to %s (%d episodes) in %.1f s", target, episodes, seconds)
    return BackupResult(str(target), target.stat().st_size, int(episodes), seconds)


#: the data folder's subfolder that backups taken from the API and the browser go to
BACKUPS_FOLDER = "backups"
#: what a backup's name may be (its file is ``<data>/backups/<name>.db``)
BACKUP_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.\-]{0,63}$")


def backup_to_data_folder(
    store: Store, data_dir: Path | str, name: str | None = None
) -> BackupResult:
    """:func:`backup` to ``<data_dir>/backups/<name>.db``; without a name, one from the
    time (``studio-20261221-101500``, UTC). The result's path is the file's."""
    if name is None:
        name = "studio-" + datetime.now(UTC).strftime("%Y%m%d-%H%M%S")
    if not BACKUP_NAME.match(name):
        raise InvalidValue(
            "name",
            f"{name!r}: use 1-64 letters, digits, '.', '_' or '-', starting with a letter or digit",
        )
    try:  # a backups folder that is a link out of the data folder is refused
        target = resolve_inside(Path(data_dir), BACKUPS_FOLDER, f"{name}.db")
    except ValueError as exc:
        raise InvalidValue("name", str(exc)) from None
    target.parent.mkdir(parents=True, exist_ok=True)
    return backup(store, target)


@dataclass(frozen=True)
class BackupFile:
    name: str
    file_bytes: int
    #: when it was written, ISO 8601 UTC
    modified: str


def list_backups(data_dir: Path | str) -> list[BackupFile]:
    """The backups in ``<data_dir>/backups``, newest first (half-written ones left out)."""
    folder = Path(data_dir) / BACKUPS_FOLDER
    found = []
    for path in folder.glob("*.db") if folder.is_dir() else ():
        try:
            stat = path.stat()
        except OSError:  # removed while we looked
            continue
        when = datetime.fromtimestamp(stat.st_mtime, UTC).isoformat(timespec="seconds")
        found.append((stat.st_mtime, BackupFile(path.stem, stat.st_size, when)))
    return [b for _t, b in sorted(found, key=lambda tb: -tb[0])]
