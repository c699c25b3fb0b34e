"""WebSocket ``/rig/stream``: the rig's state snapshots, live, as JSON text messages.

Each message is one snapshot (the ``GET /rig/state`` shape); ``images=jpeg|png`` embeds
the camera images as base64 (``images=none`` leaves them out; fetch
``/rig/images/{camera}`` instead). At most ``hz`` messages per second (default: the
API's ``stream_hz``, 10); a slow client skips snapshots rather than queueing them.
Token-protected APIs take ``?token=`` here.
"""

from __future__ import annotations

import asyncio
import json
import time
from typing import Literal

from fastapi import APIRouter, Query, WebSocket, WebSocketDisconnect
from starlette.concurrency import run_in_threadpool

from backend.rig.snapshot import Snapshot

router = APIRouter(tags=["stream"])


def _put_latest(q: asyncio.Queue, snap: Snapshot) -> None:
    if q.full():
        q.get_nowait()  # drop the stale one: clients get the newest state
    q.put_nowait(snap)


@router.websocket("/rig/stream")
async def stream(
    ws: WebSocket,
    images: Literal["none", "jpeg", "png"] = Query("jpeg"),
    hz: float | None = Query(None, gt=0, le=60),
) -> None:
    studio = ws.app.state.studio
    rig = studio.rig
    await ws.accept()
    if rig is None or not rig.running:
        await ws.close(code=1011, reason="the rig is not running")
        return
    rate = hz or ws.app.state.api_settings.stream_hz
    min_gap = 0.5 / rate  # slack: a 10 Hz rig with jittery periods is not throttled
    loop = asyncio.get_running_loop()
    q: asyncio.Queue[Snapshot] = asyncio.Queue(maxsize=1)
    unsubscribe = rig.hub.subscribe(lambda s: loop.call_soon_threadsafe(_put_latest, q, s))
    receiver = asyncio.create_task(_drain_incoming(ws))
    try:
        latest = rig.hub.latest
        if latest is not None:
            _put_latest(q, latest)
        last = 0.0
        # the rig renders only while someone looks: the snapshots of the first periods
        # after subscribing may still be image-less; skip those (never more than 3)
        skip_imageless = 3 if images != "none" else 0
        while not receiver.done():
            getter = asyncio.ensure_future(q.get())
            done, _ = await asyncio.wait({getter, receiver}, return_when=asyncio.FIRST_COMPLETED)
            if getter not in done:
                getter.cancel()
                break
            snap = getter.result()
            if skip_imageless and not snap.images:
                skip_imageless -= 1
                continue
            skip_imageless = 0
            wait = last + min_gap - time.monotonic()
            if wait > 0:
                await asyncio.sleep(wait)
                if not q.empty():
                    snap = q.get_nowait()
            payload = await run_in_threadpool(snap.to_json, images)
            await ws.send_text(json.dumps(payload))
            last = time.monotonic()
    except (WebSocketDisconnect, RuntimeError):
        pass
    finally:
        unsubscribe()
        receiver.cancel()


async def _drain_incoming(ws: WebSocket) -> None:
    """Read (and ignore) client messages so a disconnect is noticed promptly."""
    try:
        while True:
            await ws.receive_text()
    except (WebSocketDisconnect, RuntimeError):
        return
