"""The simulated STS sensor (DESIGN.md section 4).

- :mod:`sim.sts.config`: :class:`StsSimConfig`, the sensor's settings;
- :mod:`sim.sts.geometry`: ids, pinhole intrinsics, camera-in-tool transform;
- :mod:`sim.sts.forces`: the contact wrench on the pad (solver or pad springs);
- :mod:`sim.sts.deformation`: ray-grid footprint, Winkler indentation, dot field;
- :mod:`sim.sts.drawing`: tactile and visual frames in NumPy/OpenCV;
- :mod:`sim.sts.scene_view`: the sensor camera's MuJoCo render, membrane hidden;
- :mod:`sim.sts.simulator`: :class:`StsSimulator`, ``render(data, mode)``.

The contact bench that presses the twin's finger against a fixed sphere or plate, for
this package's tests, is ``tests/sim_sts/contact_bench.py`` (it needs the whole twin).
``sts-studio bench sensor``, which drives the finger through the STS pipeline with the
calibration run's motions, lives two rooms up, in :mod:`backend.workflows.sensor_bench`.

May import: ``sim`` only (never ``backend``, ``models`` or ``studio``).
``StsSimulator`` and ``StsSimConfig`` are imported lazily so that ``import sim.sts``
stays fast.
"""

from __future__ import annotations

from typing import Any

__all__ = ["StsSimConfig", "StsSimulator"]


def __getattr__(name: str) -> Any:
    if name == "StsSimulator":
        from sim.sts.simulator import StsSimulator

        return StsSimulator
    if name == "StsSimConfig":
        from sim.sts.config import StsSimConfig

        return StsSimConfig
    raise AttributeError(f"module 'sim.sts' has no attribute {name!r}")
