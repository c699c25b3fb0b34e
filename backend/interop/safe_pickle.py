"""Unpickling plain data only: a pickle is a program, and an untrusted one can run anything.

:func:`load_plain` reads a pickle (gzipped or not, told by its first bytes) with an
Unpickler whose ``find_class`` allows only what plain data needs: the builtins set,
frozenset, bytearray, complex and slice, ``collections.OrderedDict``, ``_codecs.encode``
(bytes in protocol-2 pickles), and numpy's array, dtype and scalar reconstructors.
Everything else (classes, functions, ``os.system``, ``builtins.eval`` ...) and persistent
ids are refused with :class:`~backend.interop.errors.UnsafePickle`.
"""

from __future__ import annotations

import gzip
import io
import pickle
from pathlib import Path
from typing import Any

from backend.interop.errors import UnsafePickle

_NUMPY = {
    "_reconstruct",  # multiarray: ndarray.__reduce__
    "scalar",  # multiarray: numpy scalars
    "_frombuffer",  # numeric: protocol-5 arrays
}
ALLOWED: frozenset[tuple[str, str]] = frozenset(
    {
        ("builtins", "set"),
        ("builtins", "frozenset"),
        ("builtins", "bytearray"),
        ("builtins", "complex"),
        ("builtins", "slice"),
        ("collections", "OrderedDict"),
        ("_codecs", "encode"),
        ("numpy", "ndarray"),
        ("numpy", "dtype"),
    }
    | {
        (f"numpy.{core}.{mod}", name)
        for core in ("core", "_core")
        for mod in ("multiarray", "numeric")
        for name in _NUMPY
    }
)
GZIP_MAGIC = b"\x1f\x8b"


class _PlainUnpickler(pickle.Unpickler):
    def __init__(self, file: io.BufferedIOBase, path: object) -> None:
        super().__init__(file)
        self._path = path

    def find_class(self, module: str, name: str) -> Any:
        if module == "__builtin__":  # protocol <= 2 pickles name the Python 2 module
            module = "builtins"
        if (module, name) not in ALLOWED:
            raise UnsafePickle(self._path, f"{module}.{name}")
        if module.startswith("numpy.") and name in _NUMPY:
            import numpy

            core = getattr(numpy, "_core", None) or numpy.core
            return getattr(getattr(core, module.rsplit(".", 1)[1]), name)
        return super().find_class(module, name)

    def persistent_load(self, pid: Any) -> Any:
        raise UnsafePickle(self._path, f"a persistent id ({pid!r})")


def load_plain(path: Path) -> Any:
    """The plain data pickled in ``path`` (gzip-compressed or not)."""
    raw = Path(path).read_bytes()
    if raw[:2] == GZIP_MAGIC:
        try:
            raw = gzip.decompress(raw)
        except (OSError, EOFError) as exc:
            raise UnsafePickle(path, f"a damaged gzip stream ({exc})") from None
    try:
        return _PlainUnpickler(io.BytesIO(raw), path).load()
    except UnsafePickle:
        raise
    except Exception as exc:  # a truncated or garbled pickle: name it, never run more of it
        raise UnsafePickle(path, f"a damaged pickle ({type(exc).__name__}: {exc})") from None
