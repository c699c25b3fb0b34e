"""Export and import requests: checked once, run the same from the CLI, a job and the API.

An :class:`ExportRequest` or :class:`ImportRequest` is built from a plain config
(``from_config``: unknown keys and bad values are refused naming what is valid) and
checked against the store before anything runs (:meth:`check`). Paths from a job or an
HTTP client stay inside the data folder: exports go to ``<data>/exports/<name>``,
imports read ``<data>/<path>``; the command line may name any path.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, get_args

from backend import store as st
from backend.datadir import resolve_inside
from backend.interop.episodes import dataset_episodes
from backend.interop.importing import ImportResult
from backend.interop.lerobot_export import ExportResult, export_lerobot
from backend.interop.lerobot_import import import_lerobot, read_info
from backend.interop.output import check_output, folder_size
from backend.interop.robomimic import export_robomimic
from backend.interop.tactile_il import import_tactile_il, read_parameters
from backend.interop.video import Codec
from backend.store import values as v

ExportFormat = Literal["lerobot", "robomimic"]
ImportFormat = Literal["tactile-il", "lerobot"]
Progress = Callable[[float, str], None]
Cancelled = Callable[[], bool]
SUFFIX = {"lerobot": "", "robomimic": ".hdf5"}


def _from_config(cls: type, config: Mapping[str, Any]) -> Any:
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(config) - set(fields))
    if unknown:
        raise st.InvalidValue("config", f"unknown keys {unknown}; valid keys: {', '.join(fields)}")
    return cls(**dict(config))


def _literal(field: str, value: Any, tp: Any) -> None:
    v.choice(field, value, get_args(tp))


@dataclass(frozen=True)
class ExportRequest:
    """Export store dataset ``dataset`` as ``format``.

    name: the folder (LeRobot) or file (robomimic, ``.hdf5`` added) under
    ``<data>/exports``; default ``<dataset>-<format>``. codec: LeRobot's video codec.
    valid_fraction: robomimic's validation split.
    """

    dataset: str
    format: ExportFormat = "lerobot"
    name: str | None = None
    codec: Codec = "av1"
    valid_fraction: float = 0.1

    def __post_init__(self) -> None:
        v.text("dataset", self.dataset, max_len=64)
        _literal("format", self.format, ExportFormat)
        _literal("codec", self.codec, Codec)
        if self.name is not None:
            v.name("name", self.name)
        fraction = v.finite("valid_fraction", self.valid_fraction, minimum=0.0)
        if fraction >= 1.0:
            raise st.InvalidValue("valid_fraction", f"{fraction} must be below 1")

    @classmethod
    def from_config(cls, config: Mapping[str, Any]) -> ExportRequest:
        return _from_config(cls, config)

    def output_in(self, data_dir: Path) -> Path:
        """Where the export goes under the data folder's ``exports``."""
        name = self.name or f"{self.dataset}-{self.format}"
        if not name.endswith(SUFFIX[self.format]):
            name += SUFFIX[self.format]
        try:
            return resolve_inside(Path(data_dir), "exports", name)
        except ValueError as exc:
            raise st.InvalidValue("name", str(exc)) from None

    location_in = output_in

    def check(self, store: st.Store, out: Path) -> Path:
        """NotFound for an unknown dataset, OutputExists for an existing ``out``."""
        dataset_episodes(store, self.dataset)
        return check_output(out)

    def run(
        self,
        store: st.Store,
        out: Path,
        *,
        progress: Progress | None = None,
        cancelled: Cancelled | None = None,
    ) -> ExportResult:
        if self.format == "robomimic":
            return export_robomimic(
                store,
                dataset=self.dataset,
                out=out,
                valid_fraction=self.valid_fraction,
                progress=progress,
                cancelled=cancelled,
            )
        return export_lerobot(
            store,
            dataset=self.dataset,
            out=out,
            codec=self.codec,
            progress=progress,
            cancelled=cancelled,
        )

    def summary(self, res: ExportResult) -> dict[str, Any]:
        return {
            "path": str(res.path),
            "format": self.format,
            "episodes": res.episodes,
            "frames": res.frames,
            "bytes": folder_size(res.path),
        }

    @staticmethod
    def describe(summary: Mapping[str, Any]) -> str:
        return (
            f"exported {summary['episodes']} episodes ({summary['frames']} frames) as"
            f" {summary['format']} to {summary['path']}: {summary['bytes'] / 1e6:.1f} MB"
            f" in {summary['seconds']:.1f} s"
        )


@dataclass(frozen=True)
class ImportRequest:
    """Import the folder ``path`` in ``format`` as new episodes and a new dataset.

    dataset: its name (default from the source). quat_order and task: tactile-il only
    (the pose quaternion's order; the task name when the parameters give none).
    """

    path: str
    format: ImportFormat
    dataset: str | None = None
    quat_order: Literal["xyzw", "wxyz"] = "xyzw"
    task: str | None = None

    def __post_init__(self) -> None:
        v.text("path", self.path, max_len=4096)
        _literal("format", self.format, ImportFormat)
        _literal("quat_order", self.quat_order, Literal["xyzw", "wxyz"])
        if self.dataset is not None:
            v.name("dataset", self.dataset)
        if self.task is not None and not v.text("task", self.task, max_len=128).strip():
            raise st.InvalidValue("task", "must not be empty")

    @classmethod
    def from_config(cls, config: Mapping[str, Any]) -> ImportRequest:
        return _from_config(cls, config)

    def source_in(self, data_dir: Path) -> Path:
        """``path`` under the data folder (for jobs and the API)."""
        try:
            return resolve_inside(Path(data_dir), self.path)
        except ValueError as exc:
            raise st.InvalidValue("path", str(exc)) from None

    location_in = source_in

    def check(self, store: st.Store, source: Path) -> Path:
        """NotTheFormat when ``source`` is plainly not the format; Conflict for a taken name."""
        source = Path(source).expanduser().absolute()
        if self.format == "lerobot":
            read_info(source)
        else:
            read_parameters(source)
        if self.dataset is not None and any(
            d.name == self.dataset for d in st.list_datasets(store)
        ):
            raise st.Conflict(f"a dataset named {self.dataset!r} already exists; choose another")
        return source

    def run(
        self,
        store: st.Store,
        source: Path,
        *,
        progress: Progress | None = None,
        cancelled: Cancelled | None = None,
    ) -> ImportResult:
        if self.format == "lerobot":
            return import_lerobot(
                store, path=source, dataset=self.dataset, progress=progress, cancelled=cancelled
            )
        return import_tactile_il(
            store,
            path=source,
            dataset=self.dataset,
            quat_order=self.quat_order,
            task=self.task,
            progress=progress,
            cancelled=cancelled,
        )

    def summary(self, res: ImportResult) -> dict[str, Any]:
        return {"dataset": res.dataset, "episodes": res.episode_ids, "format": self.format}

    @staticmethod
    def describe(summary: Mapping[str, Any]) -> str:
        return (
            f"imported {len(summary['episodes'])} episodes ({summary['format']}) as dataset"
            f" {summary['dataset']!r} in {summary['seconds']:.1f} s"
        )


def execute(
    req: ExportRequest | ImportRequest,
    store: st.Store,
    location: Path,
    *,
    progress: Progress | None = None,
    cancelled: Cancelled | None = None,
) -> dict[str, Any]:
    """Check ``req`` against the store and ``location`` and run it; return its summary with
    ``seconds``, the wall time of the run."""
    checked = req.check(store, location)
    t0 = time.monotonic()
    if isinstance(req, ExportRequest):  # two branches only so that each call is typed
        summary = req.summary(req.run(store, checked, progress=progress, cancelled=cancelled))
    else:
        summary = req.summary(req.run(store, checked, progress=progress, cancelled=cancelled))
    return {**summary, "seconds": round(time.monotonic() - t0, 2)}
