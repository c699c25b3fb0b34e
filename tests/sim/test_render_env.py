"""The offscreen-rendering defaults: headless EGL and llvmpipe drawing in the caller's
thread, applied by ``sts-studio`` before any GL context, never over a user's setting,
and changing no pixel."""

from __future__ import annotations

import os
import subprocess
import sys

from sim.render_env import RENDER_DEFAULTS, apply_render_defaults

_CLEAN = {k: v for k, v in os.environ.items() if k not in RENDER_DEFAULTS}

_FRAMES = """
import hashlib
from sim.twin import Twin
twin = Twin()
twin.reset(task="GlassKnobOpen", seed=3)
for _ in range(5):
    twin.step_control()
twin.set_sts_mode("tactile")
sts = twin.render_sts()
twin.set_sts_mode("visual")
print(hashlib.sha256(twin.render_wrist().tobytes() + sts.tobytes()
                     + twin.render_sts().tobytes()).hexdigest())
"""


def test_defaults_fill_what_is_missing_and_keep_what_the_user_set() -> None:
    assert apply_render_defaults({}) == {"MUJOCO_GL": "egl", "LP_NUM_THREADS": "0"}
    mine = {"MUJOCO_GL": "osmesa", "LP_NUM_THREADS": "4"}
    assert apply_render_defaults(dict(mine)) == mine


def test_the_cli_applies_them_before_any_command() -> None:
    child = "import os, studio.cli as c; c.main(['--help']); print(os.environ['LP_NUM_THREADS'])"
    out = subprocess.run(
        [sys.executable, "-c", child], env=_CLEAN, capture_output=True, text=True, timeout=120
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip().splitlines()[-1] == "0"


def _frames_digest(env: dict[str, str]) -> str:
    out = subprocess.run(
        [sys.executable, "-c", _FRAMES], env=env, capture_output=True, text=True, timeout=300
    )
    assert out.returncode == 0, out.stderr
    return out.stdout.strip().splitlines()[-1]


def test_drawing_in_the_callers_thread_changes_no_pixel() -> None:
    base = dict(_CLEAN, MUJOCO_GL="egl")
    threaded = _frames_digest(dict(base, LP_NUM_THREADS="2"))
    caller = _frames_digest(dict(base, LP_NUM_THREADS="0"))
    assert caller == threaded
