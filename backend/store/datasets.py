"""Datasets: named, reproducible selections of complete episodes.

A dataset freezes an explicit list of episode ids at creation; when it came
from a filter, the filter is kept too (``query``) so anyone can see how the
list was made and rerun it. It also records the calibration its replays used.
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Iterable
from typing import Any

from backend.store import values as v
from backend.store.database import Store
from backend.store.episodes import EpisodeFilter, matching_episode_ids
from backend.store.errors import Conflict, DatasetNotFound, InvalidValue, NotFound
from backend.store.records import Dataset

log = logging.getLogger(__name__)


def create_dataset(
    store: Store,
    *,
    name: str,
    episode_ids: Iterable[int] | None = None,
    filter: EpisodeFilter | None = None,
    description: str = "",
    calibration_id: int | None = None,
) -> Dataset:
    """Create a dataset from explicit ``episode_ids`` or from a ``filter`` (exactly one).

    Only ``complete`` episodes may be in a dataset (aborted ones are kept for
    review, not training). calibration_id defaults to the one calibration the
    episodes were recorded with, if they agree.
    """
    name = v.name("name", name)
    description = v.text("description", description)
    if (episode_ids is None) == (filter is None):
        raise InvalidValue(
            "episode_ids/filter", "give exactly one: explicit episode_ids or a filter"
        )
    query: dict[str, Any] | None = None
    if filter is not None:
        if filter.status not in (None, "complete"):
            raise InvalidValue(
                "filter.status", f"{filter.status!r}: datasets hold complete episodes"
            )
        filter = dataclasses.replace(filter, status="complete")
        ids = matching_episode_ids(store, filter)
        query = filter.to_dict()
    else:
        ids = []
        for i in episode_ids or ():
            ids.append(_episode_id(i))
        if len(set(ids)) != len(ids):
            raise InvalidValue("episode_ids", "contains duplicates")
    if not ids:
        raise InvalidValue("episode_ids", "no episodes selected; a dataset needs at least one")
    with store.write() as db:
        marks = ",".join("?" * len(ids))
        rows: dict[int, tuple[str, int | None]] = {}
        optics: dict[int, Any] = {}
        for i, status, calibration, sensor in db.execute(
            "SELECT id, status, calibration_id, json_extract(settings, '$.sts_optics')"
            f" FROM episodes WHERE id IN ({marks})",
            ids,
        ):
            rows[i] = (status, calibration)
            optics[i] = sensor
        for i in ids:
            if i not in rows:
                raise NotFound("episode", i)
            if rows[i][0] != "complete":
                raise InvalidValue(
                    "episode_ids", f"episode {i} is {rows[i][0]}; datasets hold complete episodes"
                )
        _check_one_sensor(optics)
        if calibration_id is None:
            used = sorted({c for _s, c in rows.values() if c is not None})
            if len(used) > 1:
                raise InvalidValue(
                    "calibration_id", f"the episodes use calibrations {used}; pick one"
                )
            calibration_id = used[0] if used else None
        elif (
            db.execute("SELECT 1 FROM calibrations WHERE id = ?", (calibration_id,)).fetchone()
            is None
        ):
            raise NotFound("calibration", calibration_id)
        if db.execute("SELECT 1 FROM datasets WHERE name = ?", (name,)).fetchone() is not None:
            raise Conflict(f"a dataset named {name!r} already exists; dataset names are unique")
        db.execute(
            "INSERT INTO datasets (name, description, episode_ids, query, calibration_id, created_at)"
            " VALUES (?,?,?,?,?,?)",
            (
                name,
                description,
                v.to_json("episode_ids", ids),
                None if query is None else v.to_json("query", query),
                calibration_id,
                v.now_iso(),
            ),
        )
    log.info("dataset %s: %d episodes", name, len(ids))
    return get_dataset(store, name=name)


def _check_one_sensor(optics: dict[int, Any]) -> None:
    """InvalidValue when the episodes (id -> their settings' ``sts_optics``) recorded
    different simulated STS optics (episodes without one, physical or older, take no
    part): a policy trained on both would learn two sensors as one."""
    by_optics: dict[str, list[int]] = {}
    for i, name in optics.items():
        if isinstance(name, str):
            by_optics.setdefault(name, []).append(int(i))
    if len(by_optics) > 1:
        parts = "; ".join(
            f"{name}: {len(eps)} (e.g. {', '.join(map(str, sorted(eps)[:3]))})"
            for name, eps in sorted(by_optics.items())
        )
        raise InvalidValue(
            "episode_ids",
            f"the episodes were recorded with different STS optics ({parts}); a dataset "
            "holds one sensor's frames: pick the episodes of one (Review filters by label "
            "and task; the optics are in each episode's settings)",
        )


def _episode_id(value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise InvalidValue("episode_ids", f"{value!r} is not an integer episode id")
    return value


def _from_row(r: dict[str, Any]) -> Dataset:
    return Dataset(
        id=r["id"],
        name=r["name"],
        description=r["description"],
        episode_ids=v.from_json(r["episode_ids"]),
        query=v.from_json(r["query"]),
        calibration_id=r["calibration_id"],
        created_at=r["created_at"],
    )


def get_dataset(store: Store, *, name: str) -> Dataset:
    rows = list(store.db.query("SELECT * FROM datasets WHERE name = ?", (name,)))
    if not rows:
        known = [r[0] for r in store.db.execute("SELECT name FROM datasets ORDER BY name")]
        raise DatasetNotFound(name, known)
    return _from_row(rows[0])


def list_datasets(store: Store) -> list[Dataset]:
    """Every dataset, newest first."""
    return [_from_row(r) for r in store.db.query("SELECT * FROM datasets ORDER BY id DESC")]


def resolve_dataset(store: Store, *, name: str, skip_deleted: bool = True) -> list[int]:
    """The dataset's episode ids in their frozen order.

    skip_deleted: leave out episodes soft-deleted since the dataset was made
    (deleting is how a user says "do not use this one").
    """
    ids = get_dataset(store, name=name).episode_ids
    if not skip_deleted or not ids:
        return ids
    marks = ",".join("?" * len(ids))
    deleted = {
        r[0]
        for r in store.db.execute(
            f"SELECT id FROM episodes WHERE status = 'deleted' AND id IN ({marks})", ids
        )
    }
    return [i for i in ids if i not in deleted]
