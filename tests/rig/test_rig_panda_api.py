"""The panda_py fake has the names and parameters of the real panda-python that
``backend.rig.panda`` calls (checked against the installed package; skipped without it).

Checked against panda-python 1.1.1 (libfranka build of its wheel on PyPI). The real
classes are pybind11 bindings, so parameters are read from their docstrings'
signatures (``name(self: ..., a: ..., b: ... = ...) -> ...``).
"""

from __future__ import annotations

import importlib
import inspect
import re

import pytest

from tests.fakes import fake_panda_py

#: (module, class, method or attribute, parameters the studio passes, in order)
USED = [
    ("", "Panda", "__init__", ("hostname",)),
    ("", "Panda", "get_state", ()),
    ("", "Panda", "get_robot", ()),
    ("", "Panda", "start_controller", ("controller",)),
    ("", "Panda", "stop_controller", ()),
    ("", "Panda", "teaching_mode", ("active", "damping")),
    ("", "Panda", "move_to_joint_position", ("positions", "speed_factor")),
    ("", "Panda", "recover", ()),
    ("", "Panda", "raise_error", ()),
    ("", "Panda", "is_moving", ()),
    (
        "controllers",
        "CartesianImpedance",
        "__init__",
        ("impedance", "damping_ratio", "nullspace_stiffness", "filter_coeff"),
    ),
    (
        "controllers",
        "CartesianImpedance",
        "set_control",
        ("position", "orientation", "q_nullspace"),
    ),
    ("libfranka", "Robot", "set_ee", ("NE_T_EE",)),
    ("libfranka", "Robot", "set_k", ("EE_T_K",)),
]
#: libfranka.RobotState attributes read, and RobotMode members compared by name
STATE_FIELDS = ("q", "O_T_EE", "F_T_EE", "K_F_ext_hat_K", "robot_mode", "current_errors")
MODES = ("kIdle", "kMove", "kReflex", "kUserStopped")


def _module(root, sub: str):
    return importlib.import_module(root.__name__ + (f".{sub}" if sub else ""))


def _fake_params(fn) -> list[str]:
    return [p for p in inspect.signature(fn).parameters if p != "self"]


def _real_params(fn) -> list[list[str]]:
    """Parameter names of each overload in a pybind11 docstring."""
    doc = fn.__doc__ or ""
    out = []
    for m in re.finditer(r"\w+\(self: [^,)]+(?:, )?(.*?)\) ->", doc):
        out.append(re.findall(r"(\w+): ", m.group(1)))
    return out


def test_the_fake_has_what_the_backend_calls() -> None:
    for sub, cls, name, params in USED:
        fn = getattr(getattr(_module(fake_panda_py, sub), cls), name)
        assert _fake_params(fn)[: len(params)] == list(params), (cls, name)


def test_the_fake_matches_the_installed_panda_python() -> None:
    real = pytest.importorskip("panda_py", reason="panda-python is not installed here")
    for sub, cls, name, params in USED:
        fn = getattr(getattr(_module(real, sub), cls), name)
        overloads = _real_params(fn)
        assert any(o[: len(params)] == list(params) for o in overloads), (cls, name, overloads)
    libfranka = _module(real, "libfranka")
    for attr in STATE_FIELDS:
        assert hasattr(libfranka.RobotState, attr), attr
    for mode in MODES:
        assert getattr(libfranka.RobotMode, mode).name == mode
        assert getattr(fake_panda_py.libfranka.RobotMode, mode).name == mode
