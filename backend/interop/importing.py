"""Writing parsed episodes into the store as one new dataset, all or nothing.

An importer parses and checks its whole input first (:class:`Incoming` per episode, its
frames loaded only when written); then every episode is recorded with its provenance
and the dataset created. If anything fails or the job is cancelled on the way, the
episodes already written are soft-deleted with the reason (the store never removes a
row) and no dataset is made.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from backend import store as st
from backend.interop.episodes import EpisodeData, discard_episodes, write_episode
from backend.interop.errors import Cancelled
from backend.store import values as v

Progress = Callable[[float, str], None]


@dataclass
class Incoming:
    """One episode to import: its begin/finish fields, where it came from, and its arrays.

    ``source_id``/``source_parent``: ids in the source (to link a replay to its raw demo);
    ``source_calibration``: the calibration key in the source, mapped to one created here.
    """

    meta: dict[str, Any]
    provenance: dict[str, Any]
    load: Callable[[], EpisodeData]
    source_id: Any = None
    source_parent: Any = None
    source_calibration: str | None = None
    extra: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class ImportResult:
    dataset: str
    episode_ids: list[int]


def read_json_object(
    root: Path, name: str, fail: Callable[[Path, str], Exception]
) -> dict[str, Any]:
    """The JSON object in ``root/name``; ``fail(root, why)`` when there is none to read."""
    if not root.is_dir():
        raise fail(root, "it is not a folder")
    path = root / name
    if not path.is_file():
        raise fail(root, f"{name} is missing")
    try:
        value = json.loads(path.read_text())
    except (ValueError, UnicodeDecodeError) as exc:
        raise fail(root, f"{name} is not JSON ({exc})") from None
    if not isinstance(value, dict):
        raise fail(root, f"{name} holds a {type(value).__name__}, not an object")
    return value


def check_dataset_name(store: st.Store, name: str) -> str:
    name = v.name("dataset", name)
    if any(d.name == name for d in st.list_datasets(store)):
        raise st.Conflict(f"a dataset named {name!r} already exists; choose another --dataset name")
    return name


def store_incoming(
    store: st.Store,
    items: list[Incoming],
    *,
    dataset: str,
    description: str,
    calibrations: dict[str, dict[str, Any]] | None = None,
    calibration_note: str = "",
    progress: Progress | None = None,
    cancelled: Callable[[], bool] | None = None,
) -> ImportResult:
    """Record ``items`` (raw demos before the replays that point at them) and make ``dataset``."""
    dataset = check_dataset_name(store, dataset)
    if not items:
        raise st.InvalidValue("path", "holds no episodes to import")
    order = sorted(range(len(items)), key=lambda i: items[i].meta["kind"] == "replay")
    written: list[int] = []
    id_map: dict[Any, int] = {}
    cal_map: dict[str, int] = {}
    try:
        for n, i in enumerate(order):
            if cancelled is not None and cancelled():
                raise Cancelled(f"import cancelled after {n} of {len(items)} episodes")
            item = items[i]
            meta = dict(item.meta)
            key = item.source_calibration
            if key is not None and calibrations and key in calibrations:
                if key not in cal_map:
                    cal_map[key] = st.create_calibration(
                        store,
                        params=calibrations[key],
                        notes=f"{calibration_note} (calibration {key} there)".strip(),
                    ).id
                meta["calibration_id"] = cal_map[key]
            else:
                meta["calibration_id"] = None
            parent = id_map.get(item.source_parent) if item.source_parent is not None else None
            meta["parent_id"] = parent
            if meta["kind"] == "replay" and parent is None:
                # a replay needs its raw demo in this store; without it, it comes in as raw
                meta["kind"] = "raw"
                item.provenance["kind"] = "replay"
                item.provenance["note"] = "a replay whose raw demo was not imported with it"
            new_id = write_episode(store, item.load(), meta, provenance=item.provenance)
            written.append(new_id)
            if item.source_id is not None:
                id_map[item.source_id] = new_id
            if progress is not None:
                progress((n + 1) / len(items), f"imported {n + 1}/{len(items)} episodes")
        in_order = [written[order.index(i)] for i in range(len(items))]
        st.create_dataset(store, name=dataset, episode_ids=in_order, description=description)
    except BaseException as exc:
        discard_episodes(store, written, f"import into {dataset!r} stopped: {exc}")
        raise
    return ImportResult(dataset, in_order)
