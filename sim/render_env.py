"""Environment defaults for MuJoCo's offscreen rendering.

They must be in the process environment before its first GL context is made (Mesa
reads them when it opens the display), so every entry point applies them first:
``sts-studio`` (:func:`studio.cli.main`), the job and experiment-cell processes it
starts, and the test suite. A value already set in the environment is kept.

- ``MUJOCO_GL=egl``: headless rendering, no display needed.
- ``LP_NUM_THREADS=0``: Mesa's software rasterizer (llvmpipe, what machines without a
  GPU render with) draws in the thread that asks for the frame. Its default is one
  worker thread per core, which costs more than it gains on the twin's 212 x 120
  frames: the hand-off to the workers and their spinning afterwards take a core from
  the caller. Measured on the 2-core development machine, with and without it in turn
  (three rounds of ``sts-studio bench sensor``): one STS camera render 2.5-2.7 -> 1.6-2.3
  ms, the sensor's total 8.7-9.0 -> 5.8-8.4 ms (its processing, which renders nothing,
  sped up too in the quietest round); the live rig's tick (``bench rig --record``) did
  not change beyond its noise. Images are bit for bit the same
  (``tests/sim/test_render_env.py``). A hardware GL driver ignores the variable.
"""

from __future__ import annotations

import os
from collections.abc import MutableMapping

#: variable -> the value used when the environment has none
RENDER_DEFAULTS: dict[str, str] = {"MUJOCO_GL": "egl", "LP_NUM_THREADS": "0"}


def apply_render_defaults(env: MutableMapping[str, str] | None = None) -> MutableMapping[str, str]:
    """Set each of :data:`RENDER_DEFAULTS` that ``env`` (default: this process's
    environment) lacks; returns ``env``."""
    target: MutableMapping[str, str] = os.environ if env is None else env
    for name, value in RENDER_DEFAULTS.items():
        target.setdefault(name, value)
    return target
