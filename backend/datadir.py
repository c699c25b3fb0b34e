"""The one folder under which the studio writes everything."""

from __future__ import annotations

import contextlib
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


def folder_usage(root: Path) -> dict[str, int]:
    """Bytes on disk under each top-level entry of the data folder (the store file and
    its WAL, job logs, checkpoints, exports, ...), largest first; links not followed."""
    sizes: dict[str, int] = {}
    if not root.is_dir():
        return sizes
    for entry in root.iterdir():
        total = 0
        if entry.is_symlink():
            continue
        if entry.is_file():
            total = entry.stat().st_size
        else:
            for folder, _dirs, files in os.walk(entry):
                for name in files:
                    path = Path(folder) / name
                    if not path.is_symlink():
                        with contextlib.suppress(OSError):  # removed while we looked
                            total += path.stat().st_size
        sizes[entry.name] = total
    return dict(sorted(sizes.items(), key=lambda kv: -kv[1]))
