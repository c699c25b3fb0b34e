"""Finding and labelling episodes: get, list (filters, paging, failed first),
annotate, soft delete and restore.

Labelling is the only change a committed episode accepts: outcome, failure
reason, labels, notes, the review flag, and soft delete (status ``deleted``
with a reason; :func:`restore_episode` undoes it).
"""

from __future__ import annotations

import logging
from dataclasses import asdict, dataclass
from typing import Any

import sqlite_utils

from backend.store import values as v
from backend.store.database import Store
from backend.store.errors import Conflict, InvalidValue, NotFound
from backend.store.records import Episode, Page

log = logging.getLogger(__name__)

_COLUMNS = (
    "id, kind, task, parent_id, start_joints, start_tool_pose, seed, settings, calibration_id,"
    " policy_id, outcome, failure_reason, labels, notes, review, status, abort_reason,"
    " deleted_reason, created_at, ended_at, step_count, deleted_at, purged_at"
)
_ORDER_SQL = {
    "newest": "id DESC",
    "oldest": "id ASC",
    "failed_first": "CASE outcome WHEN 'failure' THEN 0 WHEN 'unknown' THEN 1 ELSE 2 END, id DESC",
}
_UNSET: Any = object()


@dataclass(frozen=True)
class EpisodeFilter:
    """Which episodes to match; ``None`` fields match everything.

    Deleted episodes are left out unless ``include_deleted`` or ``status="deleted"``.
    label matches episodes carrying that label; review matches the review flag.
    """

    kind: str | None = None
    task: str | None = None
    outcome: str | None = None
    status: str | None = None
    label: str | None = None
    parent_id: int | None = None
    calibration_id: int | None = None
    policy_id: int | None = None
    review: bool | None = None
    include_deleted: bool = False

    def __post_init__(self) -> None:
        if self.kind is not None:
            v.choice("kind", self.kind, v.KINDS)
        if self.outcome is not None:
            v.choice("outcome", self.outcome, v.OUTCOMES)
        if self.status is not None:
            v.choice("status", self.status, v.STATUSES)
        for key in ("parent_id", "calibration_id", "policy_id"):
            v.optional_int(key, getattr(self, key))
        if self.review is not None and not isinstance(self.review, bool):
            raise InvalidValue("review", f"{self.review!r} is not true or false")

    def where(self) -> tuple[str, list[Any]]:
        """SQL WHERE clause (without the keyword) and its parameters."""
        clauses: list[str] = []
        params: list[Any] = []
        for column in (
            "kind",
            "task",
            "outcome",
            "status",
            "parent_id",
            "calibration_id",
            "policy_id",
        ):
            value = getattr(self, column)
            if value is not None:
                clauses.append(f"{column} = ?")
                params.append(value)
        if self.label is not None:
            clauses.append("EXISTS (SELECT 1 FROM json_each(episodes.labels) WHERE value = ?)")
            params.append(self.label)
        if self.review is not None:
            clauses.append("review = ?")
            params.append(1 if self.review else 0)
        if not self.include_deleted and self.status is None:
            clauses.append("status != 'deleted'")
        return (" AND ".join(clauses) or "1"), params

    def to_dict(self) -> dict[str, Any]:
        return {k: val for k, val in asdict(self).items() if val is not None}


def episode_from_row(row: Any) -> Episode:
    r = dict(row) if not isinstance(row, dict) else row
    return Episode(
        id=r["id"],
        kind=r["kind"],
        task=r["task"],
        parent_id=r["parent_id"],
        start_joints=v.from_json(r["start_joints"]),
        start_tool_pose=v.from_json(r["start_tool_pose"]),
        seed=r["seed"],
        settings=v.from_json(r["settings"]),
        calibration_id=r["calibration_id"],
        policy_id=r["policy_id"],
        outcome=r["outcome"],
        failure_reason=r["failure_reason"],
        labels=v.from_json(r["labels"]),
        notes=r["notes"],
        review=bool(r["review"]),
        status=r["status"],
        abort_reason=r["abort_reason"],
        deleted_reason=r["deleted_reason"],
        created_at=r["created_at"],
        ended_at=r["ended_at"],
        step_count=r["step_count"],
        deleted_at=r["deleted_at"],
        purged_at=r["purged_at"],
    )


def require_episode(db: sqlite_utils.Database, episode_id: Any) -> dict[str, Any]:
    """The episode row as a dict, or NotFound naming the id."""
    if isinstance(episode_id, bool) or not isinstance(episode_id, int):
        raise InvalidValue("episode_id", f"{episode_id!r} is not an integer id")
    rows = list(db.query(f"SELECT {_COLUMNS} FROM episodes WHERE id = ?", (episode_id,)))
    if not rows:
        raise NotFound("episode", episode_id)
    return rows[0]


def get_episode(store: Store, *, episode_id: int) -> Episode:
    return episode_from_row(require_episode(store.db, episode_id))


def list_episodes(
    store: Store,
    *,
    filter: EpisodeFilter | None = None,
    order: str = "newest",
    limit: int = 50,
    offset: int = 0,
    **filters: Any,
) -> Page[Episode]:
    """One page of episodes matching ``filter`` (or the same fields as keywords).

    order: ``newest`` (default), ``oldest`` or ``failed_first`` (failures,
    then unknown outcomes, then successes; newest first within each).
    """
    if filter is not None and filters:
        raise InvalidValue("filter", "give either filter= or filter keywords, not both")
    if filter is None:
        try:
            filter = EpisodeFilter(**filters)
        except TypeError:
            valid = ", ".join(EpisodeFilter.__dataclass_fields__)
            raise InvalidValue(
                "filter", f"unknown field in {sorted(filters)}; valid: {valid}"
            ) from None
    v.choice("order", order, v.EPISODE_ORDERS)
    limit, offset = v.paging(limit, offset)
    where, params = filter.where()
    db = store.db
    total = db.execute(f"SELECT count(*) FROM episodes WHERE {where}", params).fetchone()[0]
    rows = db.query(
        f"SELECT {_COLUMNS} FROM episodes WHERE {where} ORDER BY {_ORDER_SQL[order]}"
        " LIMIT ? OFFSET ?",
        [*params, limit, offset],
    )
    return Page([episode_from_row(r) for r in rows], int(total), limit, offset)


def matching_episode_ids(store: Store, filter: EpisodeFilter) -> list[int]:
    """Every matching episode id, oldest first."""
    where, params = filter.where()
    return [
        r[0] for r in store.db.execute(f"SELECT id FROM episodes WHERE {where} ORDER BY id", params)
    ]


def annotate_episode(
    store: Store,
    *,
    episode_id: int,
    outcome: str | None = None,
    failure_reason: str | None = _UNSET,
    labels: Any = None,
    add_labels: Any = (),
    remove_labels: Any = (),
    notes: str | None = None,
    review: bool | None = None,
) -> Episode:
    """Change an episode's labelling; fields left out stay as they are.

    labels replaces the list; add_labels/remove_labels edit it. Setting an
    outcome other than ``failure`` clears the failure reason.
    """
    sets: dict[str, Any] = {}
    if outcome is not None:
        sets["outcome"] = v.choice("outcome", outcome, v.OUTCOMES)
    if notes is not None:
        sets["notes"] = v.text("notes", notes)
    if review is not None:
        if not isinstance(review, bool):
            raise InvalidValue("review", f"{review!r} is not true or false")
        sets["review"] = 1 if review else 0
    add, remove = v.labels(add_labels), v.labels(remove_labels)
    with store.write() as db:
        row = require_episode(db, episode_id)
        new_outcome = sets.get("outcome", row["outcome"])
        if failure_reason is not _UNSET:
            if failure_reason is not None:
                failure_reason = v.text("failure_reason", failure_reason, max_len=500)
                if new_outcome != "failure":
                    raise InvalidValue(
                        "failure_reason",
                        f"only a failure has a reason (outcome is {new_outcome!r})",
                    )
            sets["failure_reason"] = failure_reason
        elif new_outcome != "failure":
            sets["failure_reason"] = None
        if labels is not None or add or remove:
            current = v.labels(labels) if labels is not None else v.from_json(row["labels"])
            current = [x for x in current if x not in remove] + [x for x in add if x not in current]
            sets["labels"] = v.to_json("labels", current)
        if sets:
            assignments = ", ".join(f"{k} = ?" for k in sets)
            db.execute(
                f"UPDATE episodes SET {assignments} WHERE id = ?", (*sets.values(), episode_id)
            )
    return get_episode(store, episode_id=episode_id)


def delete_episode(store: Store, *, episode_id: int, reason: str) -> Episode:
    """Soft-delete: the episode stays in the file, hidden from listings and datasets."""
    reason = v.text("reason", reason, max_len=500)
    if not reason.strip():
        raise InvalidValue("reason", "say why the episode is deleted")
    with store.write() as db:
        row = require_episode(db, episode_id)
        if row["status"] == "recording":
            raise Conflict(f"episode {episode_id} is still recording; finish or abort it first")
        if row["status"] == "deleted":
            raise Conflict(f"episode {episode_id} is already deleted ({row['deleted_reason']})")
        db.execute(
            "UPDATE episodes SET status = 'deleted', deleted_reason = ?, deleted_at = ?"
            " WHERE id = ?",
            (reason, v.now_iso(), episode_id),
        )
    log.info("episode %d deleted: %s", episode_id, reason)
    return get_episode(store, episode_id=episode_id)


def restore_episode(store: Store, *, episode_id: int) -> Episode:
    """Undo a soft delete: back to ``aborted`` if it was aborted, else ``complete``."""
    with store.write() as db:
        row = require_episode(db, episode_id)
        if row["status"] != "deleted":
            raise Conflict(
                f"episode {episode_id} is {row['status']}, not deleted; nothing to restore"
            )
        if row["purged_at"] is not None:
            raise Conflict(
                f"episode {episode_id} was purged on {row['purged_at']}: its steps and frames "
                "are gone, so it cannot be restored"
            )
        status = "aborted" if row["abort_reason"] is not None else "complete"
        db.execute(
            "UPDATE episodes SET status = ?, deleted_reason = NULL, deleted_at = NULL WHERE id = ?",
            (status, episode_id),
        )
    return get_episode(store, episode_id=episode_id)
