"""Allowed values and the checks that turn bad input into clear errors."""

from __future__ import annotations

import json
import math
import re
from collections.abc import Iterable, Mapping, Sequence
from datetime import UTC, datetime
from typing import Any

from backend.store.errors import InvalidValue
from sim.contract import ACTION_DELTA_DIM, ACTION_DIM, POSE_DIM
from sim.contract import CAMERAS as CAMERAS
from sim.contract import STS_MODES as STS_MODES

KINDS = ("raw", "replay", "calibration", "rollout")
OUTCOMES = ("success", "failure", "unknown")
STATUSES = ("recording", "complete", "aborted", "deleted")
JOB_STATUSES = ("queued", "running", "succeeded", "failed", "cancelled")
JOB_FINAL = ("succeeded", "failed", "cancelled")
EPISODE_ORDERS = ("newest", "oldest", "failed_first")
POSE_LEN = POSE_DIM  # x, y, z (m), qw, qx, qy, qz
JOINTS_LEN = 7  # rad
WRENCH_LEN = 4  # F~x, F~y, F~z, tau~z (unscaled)
ACTION_LENS = (ACTION_DELTA_DIM, ACTION_DIM)  # 6-DoF tool delta (m, rotvec rad) [+ mode]
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.\-]{0,63}$")


def now_iso() -> str:
    """The current time, ISO 8601 UTC with microseconds (sorts as text)."""
    return datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%S.%fZ")


def choice(field: str, value: Any, valid: Sequence[str]) -> str:
    if value not in valid:
        raise InvalidValue.choice(field, value, valid)
    return str(value)


def vector(field: str, value: Any, lengths: Iterable[int]) -> list[float]:
    """A finite float vector with one of the allowed ``lengths``."""
    allowed = tuple(lengths)
    try:
        out = [float(v) for v in value]
    except (TypeError, ValueError):
        raise InvalidValue(field, f"expected a list of {_lens(allowed)} numbers") from None
    if len(out) not in allowed:
        raise InvalidValue(field, f"has {len(out)} values; expected {_lens(allowed)}")
    if not all(math.isfinite(v) for v in out):
        raise InvalidValue(field, f"contains a non-finite value: {out}")
    return out


def optional_vector(field: str, value: Any, lengths: Iterable[int]) -> list[float] | None:
    return None if value is None else vector(field, value, lengths)


def _lens(allowed: tuple[int, ...]) -> str:
    return " or ".join(str(n) for n in allowed)


def finite(field: str, value: Any, *, minimum: float | None = None) -> float:
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise InvalidValue(field, f"{value!r} is not a number") from None
    if not math.isfinite(out):
        raise InvalidValue(field, f"{out} is not finite")
    if minimum is not None and out < minimum:
        raise InvalidValue(field, f"{out} is below the minimum {minimum}")
    return out


def optional_int(field: str, value: Any) -> int | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int):
        raise InvalidValue(field, f"{value!r} is not an integer")
    return value


def labels(value: Any) -> list[str]:
    """A list of distinct non-empty label strings (order kept)."""
    if isinstance(value, str) or not isinstance(value, Iterable):
        raise InvalidValue("labels", f"expected a list of strings, got {value!r}")
    out: list[str] = []
    for item in value:
        if not isinstance(item, str) or not item.strip() or len(item) > 64:
            raise InvalidValue("labels", f"{item!r} is not a label (1-64 characters of text)")
        if item.strip() not in out:
            out.append(item.strip())
    return out


def text(field: str, value: Any, *, max_len: int = 10_000) -> str:
    if not isinstance(value, str):
        raise InvalidValue(field, f"expected text, got {type(value).__name__}")
    if len(value) > max_len:
        raise InvalidValue(field, f"is {len(value)} characters; at most {max_len}")
    return value


def name(field: str, value: Any) -> str:
    """A name usable as a folder: 1-64 of letters, digits, ``_ . -``, starting alnum."""
    if not isinstance(value, str) or not _NAME.match(value):
        raise InvalidValue(
            field,
            f"{value!r} is not a valid name (1-64 characters: letters, digits, '_', '.', '-',"
            " starting with a letter or digit)",
        )
    return value


def json_object(field: str, value: Any) -> str:
    """Serialise a JSON object (dict); NaN/inf are refused (not JSON)."""
    if value is None:
        value = {}
    if not isinstance(value, Mapping):
        raise InvalidValue(field, f"expected a JSON object (dict), got {type(value).__name__}")
    return to_json(field, dict(value))


def to_json(field: str, value: Any) -> str:
    try:
        return json.dumps(value, allow_nan=False, separators=(",", ":"), default=_plain)
    except (TypeError, ValueError) as exc:
        raise InvalidValue(field, f"cannot be stored as JSON: {exc}") from None


def _plain(value: Any) -> Any:
    """numpy scalars and arrays -> Python numbers and lists."""
    tolist = getattr(value, "tolist", None)
    if tolist is not None:
        return tolist()
    raise TypeError(f"{type(value).__name__} is not JSON serialisable")


def from_json(value: str | None) -> Any:
    return None if value is None else json.loads(value)


def paging(limit: int, offset: int, *, max_limit: int = 1000) -> tuple[int, int]:
    if isinstance(limit, bool) or not isinstance(limit, int) or not 1 <= limit <= max_limit:
        raise InvalidValue("limit", f"{limit!r} is not in 1..{max_limit}")
    if isinstance(offset, bool) or not isinstance(offset, int) or offset < 0:
        raise InvalidValue("offset", f"{offset!r} must be an integer >= 0")
    return limit, offset


MAX_STS_MARKERS = 10_000


def sts_reference(field: str, value: Any) -> str | None:
    """JSON of an STS tracker restart: (M, 2) finite px reference markers (M may be 0:
    the tracker waited for a reference frame), or None (no restart)."""
    if value is None:
        return None
    try:
        rows = [[float(x), float(y)] for x, y in value]
    except (TypeError, ValueError):
        raise InvalidValue(field, "expected (M, 2) px marker positions") from None
    if len(rows) > MAX_STS_MARKERS:
        raise InvalidValue(field, f"{len(rows)} markers; at most {MAX_STS_MARKERS}")
    if not all(math.isfinite(c) for r in rows for c in r):
        raise InvalidValue(field, "marker positions must be finite")
    return to_json(field, {"markers": rows})


def read_sts_reference(text: str | None) -> Any:
    """The (M, 2) float64 array :func:`sts_reference` stored, or None."""
    if text is None:
        return None
    import numpy as np

    return np.asarray(json.loads(text)["markers"], dtype=np.float64).reshape(-1, 2)
