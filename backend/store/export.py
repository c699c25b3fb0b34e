"""Export one episode to a folder under the data folder.

Layout of ``<data>/exports/<name>/``::

    episode.json            the episode row (plus schema version and frame counts)
    steps.csv               one row per step: time, poses, action, joints, mode, F~, contact
    frames/<camera>/NNNNNN.png|.jpg   the stored frames: PNG and JPEG byte for byte,
                                      the studio's zstd frames as lossless PNG

The folder is written under a temporary name and renamed when complete, so
a half-written export is never mistaken for a finished one.
"""

from __future__ import annotations

import csv
import json
import shutil
from pathlib import Path

from backend.datadir import resolve_inside
from backend.store import values as v
from backend.store.database import Store
from backend.store.episodes import get_episode
from backend.store.errors import Conflict, InvalidValue
from backend.store.images import EXTENSIONS, VIEWABLE, decode, encode
from backend.store.schema import SCHEMA_VERSION
from backend.store.steps import frame_index, get_steps

POSE_COLS = ("x", "y", "z", "qw", "qx", "qy", "qz")
WRENCH_COLS = ("Fx", "Fy", "Fz", "tau_z")


def _header() -> list[str]:
    cols = ["index", "t", "sts_mode", "mode_label", "contact"]
    cols += [f"measured_{c}" for c in POSE_COLS] + [f"desired_{c}" for c in POSE_COLS]
    cols += [f"action_{i}" for i in range(7)] + [f"q{i}" for i in range(7)]
    cols += [f"F_{c}" for c in WRENCH_COLS] + ["ground_truth"]
    return cols


def _pad(values: list[float] | None, n: int) -> list[object]:
    values = values or []
    return [*values, *([""] * (n - len(values)))]


def export_episode(
    store: Store,
    *,
    episode_id: int,
    data_dir: Path,
    name: str | None = None,
    overwrite: bool = False,
) -> Path:
    """Write the episode's frames and signals to ``<data_dir>/exports/<name>``; return the folder.

    name defaults to ``episode-<id>``; it may not leave the data folder.
    """
    episode = get_episode(store, episode_id=episode_id)
    name = v.name("name", name) if name is not None else f"episode-{episode_id:06d}"
    try:
        target = resolve_inside(Path(data_dir), "exports", name)
    except ValueError as exc:
        raise InvalidValue("name", str(exc)) from None
    if target.exists() and not overwrite:
        raise Conflict(f"export folder {target} already exists; choose another name or overwrite")
    tmp = target.with_name(f".{target.name}.partial")
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)

    steps = get_steps(store, episode_id=episode_id, images=True, encoded=True)
    counts: dict[str, int] = {}
    with (tmp / "steps.csv").open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(_header())
        for s in steps:
            writer.writerow(
                [
                    s.index,
                    s.t,
                    s.sts_mode,
                    s.mode_label or "",
                    int(s.contact),
                    *_pad(s.measured_pose, 7),
                    *_pad(s.desired_pose, 7),
                    *_pad(s.action, 7),
                    *_pad(s.joints, 7),
                    *_pad(s.wrench, 4),
                    "" if s.ground_truth is None else json.dumps(s.ground_truth),
                ]
            )
    by_index = {s.index: s for s in steps}
    for index, camera, fmt in frame_index(store, episode_id=episode_id):
        folder = tmp / "frames" / camera
        folder.mkdir(parents=True, exist_ok=True)
        data = by_index[index].images[camera]
        assert isinstance(data, bytes)  # encoded=True above
        if fmt not in VIEWABLE:  # an image viewer opens what an export holds
            data, fmt = encode(decode(data), "png", png_min_saving=0.0).data, "png"
        (folder / f"{index:06d}{EXTENSIONS[fmt]}").write_bytes(data)
        counts[camera] = counts.get(camera, 0) + 1
    meta = {"schema_version": SCHEMA_VERSION, "episode": episode.to_dict(), "frames": counts}
    (tmp / "episode.json").write_text(json.dumps(meta, indent=2) + "\n")
    if target.exists():
        shutil.rmtree(target)
    tmp.rename(target)
    return target
