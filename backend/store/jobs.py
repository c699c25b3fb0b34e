"""Jobs: rows for subprocess work (training, sweeps, exports) with a frozen config.

Status moves ``queued -> running -> succeeded | failed | cancelled`` (or
``queued -> cancelled``); a finished job never changes. The job process
reports progress (0..1) and a message through :func:`update_job`; a user
asks it to stop with :func:`request_cancel`, which the job polls
(``Job.cancel_requested``) and the runner enforces by signal.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping
from typing import Any

import sqlite_utils

from backend.store import values as v
from backend.store.database import Store
from backend.store.errors import Conflict, InvalidValue, NotFound
from backend.store.procs import is_running
from backend.store.records import Job, Page

log = logging.getLogger(__name__)

_NEXT: dict[str, tuple[str, ...]] = {
    "queued": ("queued", "running", "failed", "cancelled"),
    "running": ("running", "succeeded", "failed", "cancelled"),
}
_UNSET: Any = object()
ORPHANED = "interrupted: job process ended without reporting a result"


def _from_row(r: dict[str, Any]) -> Job:
    return Job(
        id=r["id"],
        kind=r["kind"],
        config=v.from_json(r["config"]),
        status=r["status"],
        progress=r["progress"],
        message=r["message"],
        pid=r["pid"],
        log_path=r["log_path"],
        cancel_requested=bool(r["cancel_requested"]),
        created_at=r["created_at"],
        started_at=r["started_at"],
        ended_at=r["ended_at"],
        result=v.from_json(r["result"]),
    )


def _row(db: sqlite_utils.Database, job_id: Any) -> dict[str, Any]:
    if isinstance(job_id, bool) or not isinstance(job_id, int):
        raise InvalidValue("job_id", f"{job_id!r} is not an integer id")
    rows = list(db.query("SELECT * FROM jobs WHERE id = ?", (job_id,)))
    if not rows:
        raise NotFound("job", job_id)
    return rows[0]


def create_job(store: Store, *, kind: str, config: Mapping[str, Any]) -> Job:
    """A queued job; ``config`` (a JSON object) is frozen from here on."""
    kind = v.name("kind", kind)
    config_json = v.json_object("config", config)
    with store.write() as db:
        cur = db.execute(
            "INSERT INTO jobs (kind, config, created_at) VALUES (?,?,?)",
            (kind, config_json, v.now_iso()),
        )
    return get_job(store, job_id=int(cur.lastrowid or 0))


def get_job(store: Store, *, job_id: int) -> Job:
    return _from_row(_row(store.db, job_id))


def list_jobs(
    store: Store,
    *,
    status: str | None = None,
    kind: str | None = None,
    limit: int = 50,
    offset: int = 0,
) -> Page[Job]:
    """Jobs, newest first, optionally of one status and/or kind."""
    limit, offset = v.paging(limit, offset)
    clauses: list[str] = []
    params: list[Any] = []
    if status is not None:
        clauses.append("status = ?")
        params.append(v.choice("status", status, v.JOB_STATUSES))
    if kind is not None:
        clauses.append("kind = ?")
        params.append(kind)
    where = " AND ".join(clauses) or "1"
    db = store.db
    total = db.execute(f"SELECT count(*) FROM jobs WHERE {where}", params).fetchone()[0]
    rows = db.query(
        f"SELECT * FROM jobs WHERE {where} ORDER BY id DESC LIMIT ? OFFSET ?",
        [*params, limit, offset],
    )
    return Page([_from_row(r) for r in rows], int(total), limit, offset)


def update_job(
    store: Store,
    *,
    job_id: int,
    status: str | None = None,
    progress: float | None = None,
    message: str | None = None,
    pid: int | None = None,
    log_path: str | None = None,
    result: Mapping[str, Any] | None = _UNSET,
) -> Job:
    """Report on a job; fields left out stay. Timestamps follow the status.

    progress: 0..1. Moving to ``running`` sets started_at; to a final status
    sets ended_at (and progress 1 on success). A finished job raises Conflict.
    """
    sets: dict[str, Any] = {}
    if status is not None:
        sets["status"] = v.choice("status", status, v.JOB_STATUSES)
    if progress is not None:
        p = v.finite("progress", progress, minimum=0.0)
        if p > 1.0:
            raise InvalidValue("progress", f"{p} is above 1; progress is a fraction in 0..1")
        sets["progress"] = p
    if message is not None:
        sets["message"] = v.text("message", message, max_len=2000)
    if pid is not None:
        sets["pid"] = v.optional_int("pid", pid)
    if log_path is not None:
        sets["log_path"] = v.text("log_path", str(log_path), max_len=4096)
    if result is not _UNSET:
        sets["result"] = None if result is None else v.json_object("result", result)
    with store.write() as db:
        row = _row(db, job_id)
        current = row["status"]
        if current in v.JOB_FINAL:
            raise Conflict(f"job {job_id} already {current}; a finished job never changes")
        new = sets.get("status", current)
        if new not in _NEXT[current]:
            raise InvalidValue(
                "status", f"job {job_id} is {current}; it can move to {', '.join(_NEXT[current])}"
            )
        if new == "running" and current != "running":
            sets["started_at"] = v.now_iso()
        if new in v.JOB_FINAL:
            sets["ended_at"] = v.now_iso()
            if new == "succeeded":
                sets.setdefault("progress", 1.0)
        if sets:
            assignments = ", ".join(f"{k} = ?" for k in sets)
            db.execute(f"UPDATE jobs SET {assignments} WHERE id = ?", (*sets.values(), job_id))
    if "status" in sets and new != current:
        log.info("job %d: %s -> %s", job_id, current, new)
    return get_job(store, job_id=job_id)


def request_cancel(store: Store, *, job_id: int) -> Job:
    """Ask a job to stop. A queued job is cancelled at once; a running one is flagged."""
    with store.write() as db:
        row = _row(db, job_id)
        if row["status"] == "queued":
            db.execute(
                "UPDATE jobs SET status = 'cancelled', cancel_requested = 1, ended_at = ? WHERE id = ?",
                (v.now_iso(), job_id),
            )
        elif row["status"] == "running":
            db.execute("UPDATE jobs SET cancel_requested = 1 WHERE id = ?", (job_id,))
        else:
            raise Conflict(f"job {job_id} already {row['status']}; nothing to cancel")
    return get_job(store, job_id=job_id)


def fail_orphaned_jobs(store: Store) -> list[int]:
    """Mark ``running`` jobs whose process (``pid``) has ended as ``failed``; return their ids.

    For the job runner at start-up: a job killed with its parent never
    reports. Jobs without a pid are left alone (they may still be starting).
    """
    with store.write() as db:
        rows = db.execute("SELECT id, pid FROM jobs WHERE status = 'running'").fetchall()
        dead = [job_id for job_id, pid in rows if pid is not None and not is_running(pid)]
        for job_id in dead:
            db.execute(
                "UPDATE jobs SET status = 'failed', message = ?, ended_at = ? WHERE id = ?",
                (ORPHANED, v.now_iso(), job_id),
            )
    for job_id in dead:
        log.warning("job %d: %s; marked failed", job_id, ORPHANED)
    return dead
