"""Observation keys a policy may take, and their shapes.

Images are uint8 RGB, (H, W, 3) per step as stored and (B, 3, H, W) as batched tensors.
Poses are relative to the episode's start (:func:`sim.transforms.relative_pose`; sizes in
:mod:`sim.contract`): ``rel_pose`` is (7,) = xyz in m + unit quaternion wxyz;
``prev_rel_poses`` is (5, 7), the five previous relative poses, most recent first.
"""

from __future__ import annotations

from collections.abc import Iterable

from models.errors import ObservationKeyError

WRIST_RGB = "wrist_rgb"
STS_RGB = "sts_rgb"
REL_POSE = "rel_pose"
PREV_REL_POSES = "prev_rel_poses"

IMAGE_KEYS = (WRIST_RGB, STS_RGB)
POSE_KEYS = (REL_POSE, PREV_REL_POSES)
ALL_KEYS = IMAGE_KEYS + POSE_KEYS

#: Named observation sets (used by the CLI and the UI); any non-empty subset is allowed.
OBSERVATION_SETS: dict[str, tuple[str, ...]] = {
    "all": ALL_KEYS,
    "wrist+sts+pose": (WRIST_RGB, STS_RGB, REL_POSE),
    "no-sts": (WRIST_RGB, REL_POSE, PREV_REL_POSES),
    "no-wrist": (STS_RGB, REL_POSE, PREV_REL_POSES),
    "no-pose": (WRIST_RGB, STS_RGB),
    # the paper's names for its ablations (section 9): the pose is the relative pose with
    # its history, as in "all"
    "wrist+pose": (WRIST_RGB, REL_POSE, PREV_REL_POSES),
    "sts+pose": (STS_RGB, REL_POSE, PREV_REL_POSES),
    "wrist": (WRIST_RGB,),
}


def validate_keys(keys: Iterable[str]) -> tuple[str, ...]:
    """Return ``keys`` in canonical order; raise ObservationKeyError for unknown or empty sets."""
    keys = tuple(keys)
    unknown = [k for k in keys if k not in ALL_KEYS]
    if unknown:
        raise ObservationKeyError(
            f"unknown observation key(s) {unknown}; valid keys: {', '.join(ALL_KEYS)}"
        )
    if not keys:
        raise ObservationKeyError(
            f"an observation set needs at least one key; valid keys: {', '.join(ALL_KEYS)}"
        )
    return tuple(k for k in ALL_KEYS if k in keys)


def parse_observation_set(text: str) -> tuple[str, ...]:
    """A named set (``all``, ``no-sts``, ...) or comma-separated keys -> canonical key tuple."""
    if text in OBSERVATION_SETS:
        return OBSERVATION_SETS[text]
    keys = [k.strip() for k in text.split(",") if k.strip()]
    try:
        return validate_keys(keys)
    except ObservationKeyError as exc:
        raise ObservationKeyError(f"{exc}; or a named set: {', '.join(OBSERVATION_SETS)}") from None
