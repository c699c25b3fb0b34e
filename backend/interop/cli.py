"""``sts-studio export`` and ``sts-studio import``: the same requests the jobs and the API run.

The command line may read and write any path (it is the user's own shell); jobs and the
API stay inside the data folder.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from sim.configs import ConfigError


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
    codec: Literal["av1", "h264", "h264-lossless"] = field(
        default="av1",
        metadata={"help": "LeRobot video codec (h264-lossless keeps the STS frames exact)"},
    )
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
    from backend.interop.requests import ExportRequest

    req = _checked(
        lambda: ExportRequest(cfg.dataset, cfg.format, None, cfg.codec, cfg.valid_fraction)
    )
    return _execute(req, cfg.out, cfg.data, cfg.json)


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
    from backend.interop.requests import ImportRequest

    req = _checked(
        lambda: ImportRequest(str(cfg.path), cfg.format, cfg.dataset, cfg.quat_order, cfg.task)
    )
    return _execute(req, cfg.path, cfg.data, cfg.json)


def _checked(make: Callable[[], Any]) -> Any:
    from backend import store as st

    try:
        return make()
    except st.StoreError as exc:
        raise ConfigError(str(exc)) from None


def _execute(req: Any, location: Path, data: Path | None, as_json: bool) -> int:
    """Run the request on the store in ``data``; store errors become ConfigError (exit 2)."""
    from backend import store as st
    from backend.interop.requests import execute

    store = _store(data)
    try:
        summary = execute(req, store, location, progress=_progress)
    except st.StoreError as exc:
        raise ConfigError(str(exc)) from None
    finally:
        store.close()
    print(req.describe(summary))
    if as_json:
        print(json.dumps(summary))
    return 0
