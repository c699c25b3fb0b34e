"""One error hierarchy: every exception class the rig package defines is a RigError, so
one ``except RigError`` (and one row of the API's status table) covers them all."""

from __future__ import annotations

import importlib
import inspect
import pkgutil

import backend.rig
from backend.rig.errors import RigError


def test_every_exception_the_rig_defines_is_a_rig_error():
    defined = []
    for info in pkgutil.iter_modules(backend.rig.__path__, "backend.rig."):
        module = importlib.import_module(info.name)
        for _, cls in inspect.getmembers(module, inspect.isclass):
            if issubclass(cls, BaseException) and cls.__module__.startswith("backend.rig"):
                defined.append(cls)
    assert len({c.__name__ for c in defined}) >= 15  # the walk found the hierarchy
    strays = sorted(
        {f"{c.__module__}.{c.__name__}" for c in defined if not issubclass(c, RigError)}
    )
    assert not strays, f"exceptions outside the RigError hierarchy: {strays}"
