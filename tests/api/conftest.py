"""Fixtures of the API tests: a studio (rig + real SQLite file) served by uvicorn on a
free loopback port, and an httpx client for it."""

from __future__ import annotations

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))
