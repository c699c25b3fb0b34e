"""Fixtures for the store tests: a real SQLite file in tmp_path."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from backend import store as st


@pytest.fixture
def store_path(tmp_path: Path) -> Path:
    return tmp_path / "data" / st.DEFAULT_FILE_NAME


@pytest.fixture
def store(store_path: Path) -> Iterator[st.Store]:
    s = st.Store.open(store_path)
    yield s
    s.close()
