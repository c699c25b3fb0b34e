"""An episode's steps (signals) and its stored frames (lossless STS frames, JPEG or
lossless wrist frames; see :mod:`backend.store.images`)."""

from __future__ import annotations

from typing import Annotated, Any, Literal

import numpy as np
from fastapi import APIRouter, Path, Query
from fastapi.responses import Response

from backend import store as st
from backend.api.deps import StoreDep
from backend.api.errors import BadRequest
from backend.api.routes.episodes import EpisodeId
from backend.api.routes.rig import ERRORS
from backend.api.schemas.episodes import FrameRef, StepOut
from backend.rig.snapshot import MEDIA_TYPES, encode_image
from backend.store.images import MEDIA_TYPES as STORED_TYPES
from backend.store.images import VIEWABLE, decode
from sim.contract import CameraName

router = APIRouter(prefix="/episodes/{episode_id}", tags=["steps"])


@router.get("/steps", response_model=list[StepOut], responses=ERRORS)
def get_steps(
    store: StoreDep,
    episode_id: EpisodeId,
    start: Annotated[int, Query(ge=0, le=2**62)] = 0,
    stop: Annotated[int | None, Query(ge=0, le=2**62)] = None,
) -> Any:
    """Steps ``start <= index < stop`` (signals only; frames via ``/frames/...``)."""
    if stop is not None and stop < start:
        raise BadRequest(f"stop ({stop}) must not be below start ({start})")
    cameras: dict[int, list[str]] = {}
    for index, camera, _fmt in st.frame_index(store, episode_id=episode_id):
        cameras.setdefault(index, []).append(camera)
    return [
        {**s.to_dict(), "frames": cameras.get(s.index, [])}
        for s in st.get_steps(store, episode_id=episode_id, start=start, stop=stop)
    ]


@router.get("/frames", response_model=list[FrameRef], responses=ERRORS)
def list_frames(store: StoreDep, episode_id: EpisodeId) -> Any:
    return [
        {
            "index": i,
            "camera": cam,
            "format": fmt,
            "url": f"/episodes/{episode_id}/frames/{i}/{cam}",
        }
        for i, cam, fmt in st.frame_index(store, episode_id=episode_id)
    ]


@router.get(
    "/frames/{index}/{camera}",
    response_class=Response,
    responses={
        200: {"content": {"image/png": {}, "image/jpeg": {}, STORED_TYPES["zstd"]: {}}},
        **ERRORS,
    },
)
def get_frame(
    store: StoreDep,
    episode_id: EpisodeId,
    index: Annotated[int, Path(ge=0, le=2**62)],
    camera: CameraName,
    format: Literal["auto", "stored", "png", "jpeg"] = Query(
        "auto",
        description="auto: the stored bytes when a browser shows them (PNG, JPEG), else"
        " lossless PNG; stored: the bytes as stored (the studio's zstd layout for STS"
        " frames since schema 5, see backend.store.images); png/jpeg: transcoded",
    ),
) -> Response:
    """One frame: as stored, or transcoded (an STS frame stored in the studio's zstd
    layout comes as lossless PNG unless ``format=stored``)."""
    frame = st.get_frame(store, episode_id=episode_id, index=index, camera=camera)
    if format == "stored" or frame.format == format:
        return Response(frame.data, media_type=frame.media_type)
    if format == "auto":
        if frame.format in VIEWABLE:
            return Response(frame.data, media_type=frame.media_type)
        format = "png"
    rgb = decode(frame.data, frame.channels)
    if rgb.ndim == 2:
        rgb = np.repeat(rgb[..., None], 3, axis=2)
    return Response(encode_image(rgb, format), media_type=MEDIA_TYPES[format])
