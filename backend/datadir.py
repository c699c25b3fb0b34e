"""The one folder under which the studio writes everything."""

from __future__ import annotations

import os
from pathlib import Path


def default_data_dir() -> Path:
    """``$STS_STUDIO_DATA`` if set, else ``$XDG_DATA_HOME/sts-studio`` (``~/.local/share/sts-studio``)."""
    env = os.environ.get("STS_STUDIO_DATA")
    if env:
        return Path(env).expanduser()
    xdg = os.environ.get("XDG_DATA_HOME") or str(Path.home() / ".local" / "share")
    return Path(xdg) / "sts-studio"


def resolve_inside(root: Path, *parts: str) -> Path:
    """Join ``parts`` under ``root`` and refuse anything that would leave it.

    Raises ValueError naming the offending part (absolute paths, ``..``,
    symlinks escaping the folder).
    """
    base = root.resolve()
    candidate = base.joinpath(*parts).resolve()
    if candidate != base and base not in candidate.parents:
        raise ValueError(f"path {'/'.join(parts)!r} leaves the data folder {base}")
    return candidate
