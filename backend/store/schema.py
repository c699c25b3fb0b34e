"""The store's schema as an ordered list of migrations (``PRAGMA user_version``).

A migration, once released, is never edited: a change to the schema is a new
entry at the end. :func:`migrate` brings a file up to :data:`SCHEMA_VERSION`
inside one ``BEGIN IMMEDIATE`` transaction, so two processes opening the same
old file at once migrate it exactly once, and refuses a file from a newer
studio (:class:`~backend.store.errors.SchemaTooNew`).

Conventions: JSON columns hold TEXT written by :mod:`json` (lists of floats
for poses, objects for settings); poses are ``[x, y, z, qw, qx, qy, qz]``
(m, quaternion wxyz, robot base frame); timestamps are ISO 8601 UTC text.
"""

from __future__ import annotations

import logging
import sqlite3
from collections.abc import Callable
from dataclasses import dataclass

import sqlite_utils

from backend.store.errors import SchemaError, SchemaTooNew

log = logging.getLogger(__name__)

_V1 = """
CREATE TABLE calibrations (
    id INTEGER PRIMARY KEY,
    version INTEGER NOT NULL UNIQUE,
    created_at TEXT NOT NULL,
    params TEXT NOT NULL,
    fit_report TEXT NOT NULL DEFAULT '{}',
    active INTEGER NOT NULL DEFAULT 0 CHECK (active IN (0, 1)),
    notes TEXT NOT NULL DEFAULT ''
);
CREATE UNIQUE INDEX calibrations_one_active ON calibrations (active) WHERE active = 1;
CREATE TABLE calibration_plots (
    calibration_id INTEGER NOT NULL REFERENCES calibrations (id),
    name TEXT NOT NULL,
    png BLOB NOT NULL,
    PRIMARY KEY (calibration_id, name)
);
CREATE TABLE jobs (
    id INTEGER PRIMARY KEY,
    kind TEXT NOT NULL,
    config TEXT NOT NULL,
    status TEXT NOT NULL DEFAULT 'queued'
        CHECK (status IN ('queued', 'running', 'succeeded', 'failed', 'cancelled')),
    progress REAL NOT NULL DEFAULT 0 CHECK (progress >= 0 AND progress <= 1),
    message TEXT NOT NULL DEFAULT '',
    pid INTEGER,
    log_path TEXT,
    cancel_requested INTEGER NOT NULL DEFAULT 0 CHECK (cancel_requested IN (0, 1)),
    created_at TEXT NOT NULL,
    started_at TEXT,
    ended_at TEXT,
    result TEXT
);
CREATE INDEX jobs_status ON jobs (status, id);
CREATE TABLE models (
    id INTEGER PRIMARY KEY,
    job_id INTEGER REFERENCES jobs (id),
    dataset TEXT NOT NULL,
    observation_set TEXT NOT NULL,
    profile TEXT NOT NULL,
    seed INTEGER,
    calibration_id INTEGER REFERENCES calibrations (id),
    checkpoint_path TEXT NOT NULL,
    metrics TEXT NOT NULL DEFAULT '{}',
    created_at TEXT NOT NULL
);
CREATE INDEX models_dataset ON models (dataset);
CREATE INDEX models_job ON models (job_id);
CREATE TABLE episodes (
    id INTEGER PRIMARY KEY,
    kind TEXT NOT NULL CHECK (kind IN ('raw', 'replay', 'calibration', 'rollout')),
    task TEXT NOT NULL,
    parent_id INTEGER REFERENCES episodes (id),
    start_joints TEXT,
    start_tool_pose TEXT,
    seed INTEGER,
    settings TEXT NOT NULL DEFAULT '{}',
    calibration_id INTEGER REFERENCES calibrations (id),
    policy_id INTEGER REFERENCES models (id),
    outcome TEXT NOT NULL DEFAULT 'unknown' CHECK (outcome IN ('success', 'failure', 'unknown')),
    failure_reason TEXT,
    labels TEXT NOT NULL DEFAULT '[]',
    notes TEXT NOT NULL DEFAULT '',
    review INTEGER NOT NULL DEFAULT 0 CHECK (review IN (0, 1)),
    status TEXT NOT NULL DEFAULT 'recording'
        CHECK (status IN ('recording', 'complete', 'aborted', 'deleted')),
    abort_reason TEXT,
    deleted_reason TEXT,
    created_at TEXT NOT NULL,
    ended_at TEXT,
    step_count INTEGER NOT NULL DEFAULT 0
);
CREATE INDEX episodes_status_kind ON episodes (status, kind);
CREATE INDEX episodes_task ON episodes (task);
CREATE INDEX episodes_parent ON episodes (parent_id);
CREATE INDEX episodes_outcome ON episodes (outcome);
CREATE TABLE steps (
    episode_id INTEGER NOT NULL REFERENCES episodes (id),
    idx INTEGER NOT NULL,
    t REAL NOT NULL,
    joints TEXT,
    measured_pose TEXT NOT NULL,
    desired_pose TEXT NOT NULL,
    action TEXT,
    sts_mode TEXT NOT NULL CHECK (sts_mode IN ('visual', 'tactile')),
    mode_label TEXT CHECK (mode_label IS NULL OR mode_label IN ('visual', 'tactile')),
    wrench TEXT,
    contact INTEGER NOT NULL DEFAULT 0 CHECK (contact IN (0, 1)),
    ground_truth TEXT,
    PRIMARY KEY (episode_id, idx)
) WITHOUT ROWID;
CREATE TABLE frames (
    id INTEGER PRIMARY KEY,
    episode_id INTEGER NOT NULL REFERENCES episodes (id),
    idx INTEGER NOT NULL,
    camera TEXT NOT NULL,
    format TEXT NOT NULL CHECK (format IN ('png', 'jpeg')),
    height INTEGER NOT NULL,
    width INTEGER NOT NULL,
    channels INTEGER NOT NULL,
    data BLOB NOT NULL,
    UNIQUE (episode_id, idx, camera)
);
CREATE TABLE datasets (
    id INTEGER PRIMARY KEY,
    name TEXT NOT NULL UNIQUE,
    description TEXT NOT NULL DEFAULT '',
    episode_ids TEXT NOT NULL,
    query TEXT,
    calibration_id INTEGER REFERENCES calibrations (id),
    created_at TEXT NOT NULL
);
CREATE TRIGGER steps_only_while_recording BEFORE INSERT ON steps
WHEN (SELECT status FROM episodes WHERE id = NEW.episode_id) IS NOT 'recording'
BEGIN SELECT RAISE(ABORT, 'steps can only be added to an episode that is recording'); END;
CREATE TRIGGER frames_only_while_recording BEFORE INSERT ON frames
WHEN (SELECT status FROM episodes WHERE id = NEW.episode_id) IS NOT 'recording'
BEGIN SELECT RAISE(ABORT, 'frames can only be added to an episode that is recording'); END;
CREATE TRIGGER steps_never_change BEFORE UPDATE ON steps
BEGIN SELECT RAISE(ABORT, 'recorded steps never change'); END;
CREATE TRIGGER steps_never_deleted BEFORE DELETE ON steps
BEGIN SELECT RAISE(ABORT, 'recorded steps are never deleted (episodes are soft-deleted)'); END;
CREATE TRIGGER frames_never_change BEFORE UPDATE ON frames
BEGIN SELECT RAISE(ABORT, 'recorded frames never change'); END;
CREATE TRIGGER frames_never_deleted BEFORE DELETE ON frames
BEGIN SELECT RAISE(ABORT, 'recorded frames are never deleted (episodes are soft-deleted)'); END;
CREATE TRIGGER episodes_never_deleted BEFORE DELETE ON episodes
BEGIN SELECT RAISE(ABORT, 'episodes are soft-deleted (status deleted), never removed'); END;
CREATE TRIGGER episodes_committed_never_change
BEFORE UPDATE OF kind, task, parent_id, start_joints, start_tool_pose, seed, settings,
    calibration_id, policy_id, created_at, ended_at, step_count, abort_reason ON episodes
WHEN OLD.status IS NOT 'recording'
BEGIN SELECT RAISE(ABORT, 'a committed episode never changes, except its labels'); END;
CREATE TRIGGER episodes_status_moves BEFORE UPDATE OF status ON episodes
WHEN OLD.status IS NOT 'recording' AND NEW.status = 'recording'
BEGIN SELECT RAISE(ABORT, 'a committed episode cannot go back to recording'); END;
"""

# v2: remember which process records an episode, so that a second process
# opening the store (a job, the CLI) does not abort a recording still alive.
_V2 = """
ALTER TABLE episodes ADD COLUMN recorder_pid INTEGER;
ALTER TABLE episodes ADD COLUMN recorder_start TEXT;
CREATE INDEX episodes_recording ON episodes (status) WHERE status = 'recording';
"""

_V3 = """
CREATE TABLE label_corrections (
    id INTEGER PRIMARY KEY,
    episode_id INTEGER NOT NULL REFERENCES episodes(id),
    switch_step INTEGER NOT NULL CHECK (switch_step >= 0),
    recorded_step INTEGER,
    corrected_by TEXT NOT NULL,
    corrected_at TEXT NOT NULL,
    note TEXT NOT NULL DEFAULT ''
);
CREATE INDEX label_corrections_episode ON label_corrections (episode_id, id);
"""

# v4: the STS reference a step's F~ was read against, where the live tracker restarted
# (an episode's first tactile step, a switch to tactile): re-running the pipeline on the
# stored frames from these gives back the live F~ exactly.
_V4 = """
ALTER TABLE steps ADD COLUMN sts_reference TEXT;
"""


# v5: frames may be stored in the studio's zstd layout (backend.store.images), the STS
# frames' new default. SQLite cannot alter a CHECK constraint, and copying the frames
# table of a store of some GB to widen one would take minutes and twice the disk; the
# constraint is widened in the schema text instead, the way SQLite's documentation
# gives for loosening a CHECK ("Making Other Kinds Of Table Schema Changes"): no row
# that passed the old check can fail the new one. Where SQLite refuses that (a build in
# defensive mode forbids writing the schema), the table is rebuilt instead.
_FRAMES_CHECK_V1 = "CHECK (format IN ('png', 'jpeg'))"
_FRAMES_CHECK_V5 = "CHECK (format IN ('png', 'jpeg', 'zstd'))"


def _v5(db: sqlite_utils.Database, *, in_place: bool = True) -> None:
    (sql,) = db.execute(
        "SELECT sql FROM sqlite_master WHERE type = 'table' AND name = 'frames'"
    ).fetchone()
    if _FRAMES_CHECK_V1 not in sql:
        raise SchemaError(f"the frames table's format check is not the one schema 4 made: {sql}")
    widened = sql.replace(_FRAMES_CHECK_V1, _FRAMES_CHECK_V5)
    if in_place:
        (version,) = db.execute("PRAGMA schema_version").fetchone()
        try:
            db.execute("PRAGMA writable_schema = ON")
            db.execute(
                "UPDATE sqlite_master SET sql = ? WHERE type = 'table' AND name = 'frames'",
                (widened,),
            )
            db.execute(f"PRAGMA schema_version = {int(version) + 1}")  # connections reload
            return
        except sqlite3.DatabaseError as exc:
            log.info("store: the schema cannot be written in place (%s); rebuilding frames", exc)
        finally:
            db.execute("PRAGMA writable_schema = OFF")
    _rebuild_frames(db, widened)


def _rebuild_frames(db: sqlite_utils.Database, table_sql: str) -> None:
    """Replace the frames table by one made from ``table_sql``, rows, indexes and triggers
    kept (SQLite's 12-step procedure, inside the migration's transaction)."""
    extras = [
        r[0]
        for r in db.execute(
            "SELECT sql FROM sqlite_master WHERE tbl_name = 'frames' AND type IN"
            " ('index', 'trigger') AND sql IS NOT NULL"
        )
    ]
    db.execute(table_sql.replace("CREATE TABLE frames", "CREATE TABLE frames_v5", 1))
    db.execute("INSERT INTO frames_v5 SELECT * FROM frames")
    db.execute("DROP TABLE frames")  # its triggers go with it; nothing references it
    db.execute("ALTER TABLE frames_v5 RENAME TO frames")
    for statement in extras:
        db.execute(statement)


# v6: purging. A soft-deleted episode can be purged: its steps and frames are removed
# (the disk they held is reused, or returned by a VACUUM) and the episode row stays, with
# ``purged_at``, so that datasets, replays' parents and models still name it. Steps and
# frames stay undeletable unless their episode is marked purged, which only a deleted
# episode can be, once; a purged episode cannot be restored. ``deleted_at``: when it
# was soft-deleted (NULL for those deleted before schema 6).
_V6 = """
ALTER TABLE episodes ADD COLUMN deleted_at TEXT;
ALTER TABLE episodes ADD COLUMN purged_at TEXT;
DROP TRIGGER steps_never_deleted;
CREATE TRIGGER steps_never_deleted BEFORE DELETE ON steps
WHEN (SELECT purged_at FROM episodes WHERE id = OLD.episode_id) IS NULL
BEGIN SELECT RAISE(ABORT, 'recorded steps are never deleted, except by purging a deleted episode'); END;
DROP TRIGGER frames_never_deleted;
CREATE TRIGGER frames_never_deleted BEFORE DELETE ON frames
WHEN (SELECT purged_at FROM episodes WHERE id = OLD.episode_id) IS NULL
BEGIN SELECT RAISE(ABORT, 'recorded frames are never deleted, except by purging a deleted episode'); END;
CREATE TRIGGER episodes_purge_once_deleted BEFORE UPDATE OF purged_at ON episodes
WHEN NEW.purged_at IS NOT OLD.purged_at AND (OLD.purged_at IS NOT NULL OR OLD.status IS NOT 'deleted')
BEGIN SELECT RAISE(ABORT, 'only a deleted episode can be purged, and only once'); END;
CREATE TRIGGER episodes_purged_stay_deleted BEFORE UPDATE OF status ON episodes
WHEN OLD.purged_at IS NOT NULL AND NEW.status IS NOT 'deleted'
BEGIN SELECT RAISE(ABORT, 'a purged episode has no steps or frames left; it cannot be restored'); END;
"""


@dataclass(frozen=True)
class Migration:
    version: int
    description: str
    apply: Callable[[sqlite_utils.Database], None]


def _script(sql: str) -> Callable[[sqlite_utils.Database], None]:
    def apply(db: sqlite_utils.Database) -> None:
        db.executescript(sql)

    return apply


MIGRATIONS: tuple[Migration, ...] = (
    Migration(1, "episodes, steps, frames, calibrations, datasets, jobs, models", _script(_V1)),
    Migration(2, "recorder process identity on episodes", _script(_V2)),
    Migration(3, "mode-switch label corrections with who and when", _script(_V3)),
    Migration(4, "the STS reference where the live tracker restarted", _script(_V4)),
    Migration(5, "frames in the studio's zstd layout", _v5),
    Migration(6, "purging deleted episodes: deleted_at, purged_at", _script(_V6)),
)
SCHEMA_VERSION = MIGRATIONS[-1].version


def user_version(db: sqlite_utils.Database) -> int:
    return int(db.execute("PRAGMA user_version").fetchone()[0])


def migrate(db: sqlite_utils.Database, *, path: object, upto: int = SCHEMA_VERSION) -> int:
    """Apply the missing migrations up to ``upto``; return the version before.

    ``db`` must be in autocommit mode (no open transaction). Raises
    SchemaTooNew when the file is newer than :data:`SCHEMA_VERSION`.
    """
    db.execute("BEGIN IMMEDIATE")
    try:
        found = user_version(db)
        if found > SCHEMA_VERSION:
            raise SchemaTooNew(path, found, SCHEMA_VERSION)
        for m in MIGRATIONS:
            if found < m.version <= upto:
                log.info("store %s: migrating to schema %d (%s)", path, m.version, m.description)
                m.apply(db)
                db.execute(f"PRAGMA user_version = {int(m.version)}")
        db.execute("COMMIT")
    except BaseException:
        db.rollback()
        raise
    return found
