"""Shared test set-up: software EGL for MuJoCo and one torch thread per test process."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("STS_STUDIO_LOG", "WARNING")

try:  # keep torch from oversubscribing the 2 cores of CI
    import torch

    torch.set_num_threads(1)
except ImportError:  # pragma: no cover
    pass
