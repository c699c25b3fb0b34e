"""Ending episodes that a recording left open: a dead recorder's, or a closing store's.

An episode is ``recording`` from :func:`backend.store.recording.begin_episode`
until it is finished or aborted. If the recording process dies, the row stays
``recording``; :func:`recover_interrupted` (run by ``Store.open``) marks it
``aborted``. If a ``Store`` object is closed with episodes it began still open,
:func:`abort_unfinished` aborts them.

This module sits below ``database`` (which calls it) and knows the store only
through :class:`RecordingStore`, so opening a store loops through no module.
"""

from __future__ import annotations

import contextlib
import logging
from typing import Protocol

import sqlite_utils

from backend.store import values as v
from backend.store.errors import StoreError
from backend.store.procs import is_running

log = logging.getLogger(__name__)

INTERRUPTED = "interrupted: process ended while recording"
CLOSED = "store closed while recording"

_RECORDING = "SELECT id, recorder_pid, recorder_start FROM episodes WHERE status = 'recording'"
_ABORT = (
    "UPDATE episodes SET status = 'aborted', abort_reason = ?, ended_at = ?"
    " WHERE id = ? AND status = 'recording'"
)


class RecordingStore(Protocol):
    """What recovery needs of a store (``backend.store.database.Store`` has it)."""

    @property
    def db(self) -> sqlite_utils.Database: ...

    def write(self) -> contextlib.AbstractContextManager[sqlite_utils.Database]: ...

    # ids of the episodes this store object began and has not ended
    recording: set[int]


def _dead_recorders(db: sqlite_utils.Database) -> list[int]:
    rows = db.execute(_RECORDING).fetchall()
    return [r[0] for r in rows if not is_running(r[1], r[2])]


def recover_interrupted(store: RecordingStore) -> list[int]:
    """Abort episodes left ``recording`` by a process that no longer runs; return their ids.

    Episodes recorded by a live process (this one, or another that has the
    store open) are left alone.
    """
    if not store.db.execute(_RECORDING).fetchall():
        return []  # the usual case: no write lock needed
    with store.write() as db:
        dead = _dead_recorders(db)
        for episode_id in dead:
            db.execute(_ABORT, (INTERRUPTED, v.now_iso(), episode_id))
    for episode_id in dead:
        log.warning("episode %d: %s; marked aborted", episode_id, INTERRUPTED)
    return dead


def abort_unfinished(store: RecordingStore) -> list[int]:
    """Abort the episodes this store object began and never ended; return their ids.

    An episode another process ended (or deleted) meanwhile is only forgotten.
    """
    ended = []
    for episode_id in sorted(store.recording):
        try:
            with store.write() as db:
                aborted = db.execute(_ABORT, (CLOSED, v.now_iso(), episode_id)).rowcount == 1
        except StoreError as exc:  # e.g. a full disk: closing must still close
            log.warning(
                "episode %d could not be marked aborted (%s); the next start marks it",
                episode_id,
                exc,
            )
            aborted = False
        store.recording.discard(episode_id)
        if aborted:
            log.info("episode %d: aborted (%s)", episode_id, CLOSED)
            ended.append(episode_id)
    return ended
