"""Writing an export under a temporary sibling and renaming it into place when complete.

An export to ``out`` is written to ``.<name>.partial-<pid>`` beside it; only a finished
export is renamed to ``out``, so a failed or cancelled one never leaves anything under
the name asked for (the partial folder is removed). An ``out`` that exists is refused
before anything is written.
"""

from __future__ import annotations

import contextlib
import os
import shutil
from collections.abc import Iterator
from pathlib import Path

from backend.interop.errors import OutputExists


def check_output(out: Path) -> Path:
    """``out`` made absolute; OutputExists if something is already there."""
    out = Path(out).expanduser().absolute()
    if out.exists() or out.is_symlink():
        raise OutputExists(out)
    return out


@contextlib.contextmanager
def staged(out: Path) -> Iterator[Path]:
    """Yield a fresh temporary path beside ``out``; rename it to ``out`` when the block ends
    normally, remove it when the block raises."""
    out = check_output(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.partial-{os.getpid()}")
    _remove(tmp)
    try:
        yield tmp
        if out.exists():  # someone else made it meanwhile
            raise OutputExists(out)
        tmp.rename(out)
    finally:
        _remove(tmp)


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path, ignore_errors=True)
    elif path.exists() or path.is_symlink():
        path.unlink()


def folder_size(path: Path) -> int:
    """Bytes of every file below ``path`` (or of the file itself)."""
    if path.is_file():
        return path.stat().st_size
    return sum(p.stat().st_size for p in path.rglob("*") if p.is_file())
