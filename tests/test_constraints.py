"""constraints.txt, the versions the tests last passed with, against pyproject.toml:
a dependency added without a new lock, or a pin the two files disagree on, would let a
fresh set-up install something no test ran with."""

from __future__ import annotations

import tomllib
from pathlib import Path

from packaging.requirements import Requirement
from packaging.utils import canonicalize_name
from packaging.version import Version

ROOT = Path(__file__).resolve().parents[1]


def _locked() -> dict[str, Version]:
    pins = {}
    for line in (ROOT / "constraints.txt").read_text().splitlines():
        if line.strip() and not line.startswith("#"):
            name, _, version = line.partition("==")
            assert version, f"constraints.txt: {line!r} is not NAME==VERSION"
            pins[canonicalize_name(name)] = Version(version)
    return pins


def test_every_dependency_is_locked_within_its_declared_range() -> None:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    declared = [Requirement(r) for r in project["dependencies"]]
    declared += [
        Requirement(r) for extra in project["optional-dependencies"].values() for r in extra
    ]
    locked = _locked()
    for req in declared:
        name = canonicalize_name(req.name)
        if name == "torch":  # pinned in pyproject; its build tag differs per machine
            assert "torch" not in locked
            continue
        assert name in locked, (
            f"{req.name} is declared but not in constraints.txt: run scripts/lock"
        )
        assert req.specifier.contains(locked[name], prereleases=True), (
            f"constraints.txt has {req.name}=={locked[name]}, outside pyproject's {req}"
        )
