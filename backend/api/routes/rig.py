"""The live rig: state, motion commands (under the control lease), recording, programs.

Motion commands need the control lease's token (header ``X-Lease-Token``, returned by
``POST /rig/lease``) and count as its heartbeat; ``X-Client-Id`` is only a label. Without
the holder's token they get 409 (nobody holds it) or 423 (someone else does, named in the
message), are logged, and change nothing. Unsafe commands get 422 and
change nothing; while the rig is faulted motion gets 409 until ``POST /rig/recover``.
"""

from __future__ import annotations

from typing import Any, Literal

from fastapi import APIRouter, HTTPException, Query
from fastapi.responses import Response

from backend.api.deps import ClientDep, RigDep, TokenDep
from backend.api.schemas.common import Message
from backend.api.schemas.episodes import EpisodeOut
from backend.api.schemas.rig import (
    AbortIn,
    ActionIn,
    CommandOut,
    FinishIn,
    FreedriveIn,
    HandTargetIn,
    JointsIn,
    PoseIn,
    ProgramOut,
    RecordingStartIn,
    RecordingStopIn,
    ResetIn,
    StateOut,
    StsModeIn,
    VerdictIn,
)
from backend.rig.snapshot import MEDIA_TYPES
from sim.contract import CameraName

router = APIRouter(prefix="/rig", tags=["rig"])
ERRORS: dict[int | str, dict[str, Any]] = {
    code: {"model": Message} for code in (404, 409, 422, 423, 503)
}


def _out(result: dict[str, Any]) -> CommandOut:
    known = {k: result.get(k) for k in ("desired_pos", "desired_quat", "applied")}
    rest = {k: v for k, v in result.items() if k not in known}
    return CommandOut(**known, detail=rest)


@router.get("/state", response_model=StateOut)
def get_state(
    rig: RigDep,
    images: Literal["none", "jpeg", "png"] = Query("none", description="embed images as base64"),
    fresh: bool = Query(
        False, description="wait for the next snapshot (one that reflects earlier commands)"
    ),
) -> dict[str, Any]:
    """The latest snapshot (10 Hz). For a live feed use the WebSocket ``/rig/stream``."""
    snap = rig.latest
    if images != "none":
        snap = _with_images(rig, snap)
    if fresh:
        snap = rig.hub.wait_newer(snap.seq, timeout=5.0) or snap
    return snap.to_json(images)


def _with_images(rig: Any, snap: Any) -> Any:
    """Ask the rig to render (it renders only while someone looks) and, if the latest
    snapshot has no images because nobody did, wait for the next one (one period)."""
    rig.hub.request_images()
    for _ in range(3):  # the period in flight may have started before the request
        if snap.images:
            break
        snap = rig.hub.wait_newer(snap.seq, timeout=1.0) or snap
    return snap


@router.get(
    "/images/{camera}",
    responses={200: {"content": {"image/jpeg": {}, "image/png": {}}}, **ERRORS},
    response_class=Response,
)
def get_image(
    rig: RigDep,
    camera: CameraName,
    format: Literal["jpeg", "png"] = "jpeg",
) -> Response:
    """The latest image of a camera (``wrist`` or ``sts``)."""
    snap = _with_images(rig, rig.latest)
    if camera not in snap.images:
        raise HTTPException(404, f"no {camera} image: the rig publishes {sorted(snap.images)}")
    return Response(snap.encoded_image(camera, format), media_type=MEDIA_TYPES[format])


@router.post("/reset", response_model=CommandOut, responses=ERRORS)
def reset(body: ResetIn, rig: RigDep, client: ClientDep, token: TokenDep) -> CommandOut:
    """Put the scene in the task's start state and the arm at the seeded start pose."""
    return _out(rig.reset(body.task, body.seed, token=token, caller=client))


@router.post("/joints", response_model=CommandOut, responses=ERRORS)
def move_to_joints(body: JointsIn, rig: RigDep, client: ClientDep, token: TokenDep) -> CommandOut:
    """Go to joint angles (rad), e.g. a raw demo's start, stiff and at rest."""
    return _out(rig.move_to_joints(body.q, body.task, token=token, caller=client))


@router.post("/freedrive", response_model=CommandOut, responses=ERRORS)
def freedrive(body: FreedriveIn, rig: RigDep, client: ClientDep, token: TokenDep) -> CommandOut:
    """Freedrive on (limp, moved by hand) or off (stiff, holding where it is)."""
    return _out(rig.set_freedrive(body.on, token=token, caller=client))


@router.post("/action", response_model=CommandOut, responses=ERRORS)
def action(body: ActionIn, rig: RigDep, client: ClientDep, token: TokenDep) -> CommandOut:
    """Move the desired pose by a tool-frame delta; over the per-step caps is refused."""
    return _out(rig.apply_action(body.delta, token=token, caller=client))


@router.post("/pose", response_model=CommandOut, responses=ERRORS)
def pose(body: PoseIn, rig: RigDep, client: ClientDep, token: TokenDep) -> CommandOut:
    """Set the desired tool pose (inside the workspace box, within one step's caps)."""
    return _out(rig.set_desired_pose(body.pos, body.quat, token=token, caller=client))


@router.post("/hand-target", response_model=CommandOut, responses=ERRORS)
def hand_target(body: HandTargetIn, rig: RigDep, client: ClientDep, token: TokenDep) -> CommandOut:
    """Twin only: a simulated hand pulling the wrist toward ``pos`` (null lets go)."""
    return _out(rig.set_hand_target(body.pos, body.quat, token=token, caller=client))


@router.post("/sts-mode", response_model=CommandOut, responses=ERRORS)
def sts_mode(body: StsModeIn, rig: RigDep, client: ClientDep, token: TokenDep) -> CommandOut:
    """Switch the STS between visual and tactile; F~ re-references on a switch to tactile."""
    return _out(rig.set_sts_mode(body.mode, token=token, caller=client))


@router.post("/mode-switch", response_model=CommandOut, responses=ERRORS)
def mode_switch(rig: RigDep, client: ClientDep, token: TokenDep) -> CommandOut:
    """The operator's Mode switch during a replay with operator labels: the STS switches
    to tactile at the first step that begins after it arrived (409 when the running
    program takes none, or already switched)."""
    return _out(rig.call("mode_switch", token=token, caller=client))


@router.post("/program/finish", response_model=CommandOut, responses=ERRORS)
def finish_program(body: FinishIn, rig: RigDep, client: ClientDep, token: TokenDep) -> CommandOut:
    """End the running teach now and keep its demo (cancel aborts it instead), with the
    operator's verdict if given."""
    return _out(rig.call("finish", token=token, caller=client, **body.model_dump()))


@router.post("/verdict", response_model=CommandOut, responses=ERRORS)
def verdict(body: VerdictIn, rig: RigDep, client: ClientDep, token: TokenDep) -> CommandOut:
    """The operator's success/failure verdict on the running teach's or replay's episode:
    its outcome on hardware; on the twin it overrides the automatic check, and the
    episode's notes record both."""
    return _out(rig.call("verdict", token=token, caller=client, **body.model_dump()))


@router.post("/recover", response_model=CommandOut, responses=ERRORS)
def recover(rig: RigDep, client: ClientDep, token: TokenDep) -> CommandOut:
    """Clear a fault after making the scene safe (needs the lease)."""
    return _out(rig.recover(token=token, caller=client))


@router.post("/recording", response_model=EpisodeOut, status_code=201, responses=ERRORS)
def start_recording(body: RecordingStartIn, rig: RigDep, client: ClientDep, token: TokenDep) -> Any:
    """Start recording an episode: one step per control period until stopped."""
    return rig.start_recording(token=token, caller=client, **body.model_dump()).to_dict()


@router.post("/recording/stop", response_model=EpisodeOut, responses=ERRORS)
def stop_recording(body: RecordingStopIn, rig: RigDep, client: ClientDep, token: TokenDep) -> Any:
    """Commit the episode being recorded with its outcome."""
    kwargs = body.model_dump(exclude_none=True)
    return rig.stop_recording(token=token, caller=client, **kwargs).to_dict()


@router.post("/recording/abort", response_model=EpisodeOut, responses=ERRORS)
def abort_recording(body: AbortIn, rig: RigDep, client: ClientDep, token: TokenDep) -> Any:
    """End the episode being recorded as aborted (kept for review, not training)."""
    return rig.abort_recording(body.reason, token=token, caller=client).to_dict()


@router.get("/program", response_model=ProgramOut | None)
def get_program(rig: RigDep) -> Any:
    """The running program (teach, replay, calibrate, ...), or null."""
    handle = rig.program
    return None if handle is None else handle.to_dict()


@router.get("/program/runs/{run_id}", response_model=ProgramOut, responses=ERRORS)
def get_program_run(run_id: int, rig: RigDep) -> Any:
    """A program started on this rig (one of the latest 50), running or finished, with
    its result once it succeeded."""
    handle = rig.program_run(run_id)
    if handle is None:
        raise HTTPException(
            404, f"no program run {run_id} on this rig (only the latest 50 are kept)"
        )
    return handle.to_dict()


@router.post("/program/cancel", response_model=ProgramOut, responses=ERRORS)
def cancel_program(rig: RigDep, client: ClientDep, token: TokenDep) -> Any:
    """Cancel the running program (the lease holder only); the arm holds."""
    handle = rig.program
    if handle is None:
        raise HTTPException(404, "no program is running")
    holder = rig.lease.require(token, "cancel the program", client)
    handle.cancel(f"cancelled by {holder}")
    return handle.to_dict()
