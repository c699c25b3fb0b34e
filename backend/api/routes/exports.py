"""Exports and imports of datasets (LeRobot v3.0, robomimic hdf5, tactile-il) as jobs.

``POST /exports`` checks the request (dataset known, output name free, values valid)
and starts an ``export`` job writing ``<data>/exports/<name>``; ``GET /exports`` lists
what is there. ``POST /imports`` checks that ``path`` (inside the data folder) is the
format named and starts an ``import`` job. Watch and cancel them under ``/jobs``.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from fastapi import APIRouter
from pydantic import BaseModel, Field

from backend import store as st
from backend.api.deps import DataDirDep, StoreDep
from backend.api.routes.rig import ERRORS
from backend.api.schemas.catalog import JobOut
from backend.api.schemas.common import RequestBody
from backend.interop.output import folder_size
from backend.interop.requests import ExportRequest, ImportRequest
from backend.jobs import runner

router = APIRouter(tags=["exports"])
Name = Annotated[str, Field(min_length=1, max_length=64)]


class ExportIn(RequestBody):
    dataset: Name
    format: Literal["lerobot", "robomimic"] = "lerobot"
    name: Name | None = Field(None, description="under <data>/exports; default <dataset>-<format>")
    codec: Literal["av1", "h264", "h264-lossless"] = "av1"
    valid_fraction: float = Field(0.1, ge=0.0, lt=1.0, description="robomimic: mask/valid share")


class ImportIn(RequestBody):
    path: str = Field(min_length=1, max_length=4096, description="a folder inside the data folder")
    format: Literal["tactile-il", "lerobot"]
    dataset: Name | None = None
    quat_order: Literal["xyzw", "wxyz"] = "xyzw"
    task: str | None = Field(None, min_length=1, max_length=128)


class ExportEntry(BaseModel):
    name: str
    format: str
    bytes: int


@router.post("/exports", response_model=JobOut, status_code=201, responses=ERRORS)
def create_export(store: StoreDep, data_dir: DataDirDep, body: ExportIn) -> Any:
    config = body.model_dump(exclude_none=True)
    req = ExportRequest.from_config(config)
    req.check(store, req.output_in(data_dir))
    return runner.launch(store, "export", config, data_dir=data_dir).to_dict()


def _format_of(path: Any) -> str:
    if path.is_dir() and (path / "meta" / "info.json").is_file():
        return "lerobot"
    if path.suffix == ".hdf5":
        return "robomimic"
    return "episode" if (path / "episode.json").is_file() else "other"


@router.get("/exports", response_model=list[ExportEntry])
def list_exports(data_dir: DataDirDep) -> Any:
    """Finished exports under ``<data>/exports`` (partial ones, still being written, left out)."""
    root = data_dir / "exports"
    if not root.is_dir():
        return []
    return [
        {"name": p.name, "format": _format_of(p), "bytes": folder_size(p)}
        for p in sorted(root.iterdir())
        if not p.name.startswith(".")
    ]


@router.post("/imports", response_model=JobOut, status_code=201, responses=ERRORS)
def create_import(store: StoreDep, data_dir: DataDirDep, body: ImportIn) -> Any:
    config = body.model_dump(exclude_none=True)
    req = ImportRequest.from_config(config)
    source = req.source_in(data_dir)
    if not source.exists():
        raise st.NotFound("folder inside the data folder", req.path)
    req.check(store, source)
    return runner.launch(store, "import", config, data_dir=data_dir).to_dict()
