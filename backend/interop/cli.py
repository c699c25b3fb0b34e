"""``sts-studio export`` and ``sts-studio import``: the same requests the jobs and the API run.

The command line may read and write any path (it is the user's own shell); jobs and the
API stay inside the data folder.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

from studio.configs import ConfigError


def _store(data: Path | None):
    from backend import store as st
    from backend.datadir import default_data_dir

    folder = Path(data) if data is not None else default_data_dir()
    if not (folder / st.DEFAULT_FILE_NAME).exists():
        raise ConfigError(f"no studio store in {folder}; pass --data with the studio's data folder")
    return st.Store.open_in(folder)


def _progress(fraction: float, message: str) -> None:
    print(f"  {fraction:4.0%}  {message}", flush=True)


@dataclass
class ExportConfig:
    dataset: str = field(
        metadata={"help": "name of the store dataset to export", "positional": True}
    )
    out: Path = field(metadata={"help": "new folder (lerobot) or file (robomimic) to write"})
    format: Literal["lerobot", "robomimic"] = field(
        default="lerobot", metadata={"help": "LeRobotDataset v3.0 folder or robomimic hdf5 file"}
    )
    codec: Literal["av1", "h264"] = field(default="av1", metadata={"help": "LeRobot video codec"})
    valid_fraction: float = field(
        default=0.1, metadata={"help": "robomimic: fraction of demos in mask/valid"}
    )
    data: Path | None = field(default=None, metadata={"help": "data folder"})
    json: bool = field(default=False, metadata={"help": "print one JSON object as the last line"})

    def __post_init__(self) -> None:
        if self.out == Path():
            raise ConfigError(
                "--out is required: the new folder (lerobot) or .hdf5 file (robomimic)"
            )
        if not 0.0 <= self.valid_fraction < 1.0:
            raise ConfigError(f"--valid-fraction must be in [0, 1), got {self.valid_fraction}")


def run_export(cfg: ExportConfig) -> int:
    from backend import store as st
    from backend.interop.output import folder_size
    from backend.interop.requests import ExportRequest

    store = _store(cfg.data)
    try:
        req = ExportRequest(cfg.dataset, cfg.format, None, cfg.codec, cfg.valid_fraction)
        out = req.check(store, cfg.out)
        t0 = time.monotonic()
        res = req.run(store, out, progress=_progress)
    except st.StoreError as exc:
        raise ConfigError(str(exc)) from None
    finally:
        store.close()
    seconds = time.monotonic() - t0
    size = folder_size(res.path)
    print(
        f"exported {res.episodes} episodes ({res.frames} frames) of {cfg.dataset!r} as"
        f" {cfg.format} to {res.path}: {size / 1e6:.1f} MB in {seconds:.1f} s"
    )
    if cfg.json:
        print(
            json.dumps(
                {
                    "path": str(res.path),
                    "episodes": res.episodes,
                    "frames": res.frames,
                    "bytes": size,
                    "seconds": round(seconds, 2),
                }
            )
        )
    return 0


@dataclass
class ImportConfig:
    path: Path = field(metadata={"help": "the folder to import", "positional": True})
    format: Literal["tactile-il", "lerobot"] = field(
        metadata={"help": "tactile-il folder or a studio LeRobot v3.0 export"}
    )
    dataset: str | None = field(default=None, metadata={"help": "name of the new dataset"})
    quat_order: Literal["xyzw", "wxyz"] = field(
        default="xyzw", metadata={"help": "tactile-il: quaternion order of the poses"}
    )
    task: str | None = field(
        default=None, metadata={"help": "tactile-il: task name if the parameters give none"}
    )
    data: Path | None = field(default=None, metadata={"help": "data folder"})
    json: bool = field(default=False, metadata={"help": "print one JSON object as the last line"})


def run_import(cfg: ImportConfig) -> int:
    from backend import store as st
    from backend.interop.requests import ImportRequest

    store = _store(cfg.data)
    try:
        req = ImportRequest(str(cfg.path), cfg.format, cfg.dataset, cfg.quat_order, cfg.task)
        source = req.check(store, cfg.path)
        t0 = time.monotonic()
        res = req.run(store, source, progress=_progress)
    except st.StoreError as exc:
        raise ConfigError(str(exc)) from None
    finally:
        store.close()
    print(
        f"imported {len(res.episode_ids)} episodes from {source} as dataset {res.dataset!r}"
        f" in {time.monotonic() - t0:.1f} s"
    )
    if cfg.json:
        print(json.dumps({"dataset": res.dataset, "episodes": res.episode_ids}))
    return 0
