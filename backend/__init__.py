"""The studio's backend: everything between the robot and the user's request.

- :mod:`backend.rig`: the one owner thread of the robot (twin or Panda) and its sensors;
  commands, programs, the control lease, safety, the recorder.
- :mod:`backend.sts`: STS image processing (markers, tracking, F~, contact) and its
  benchmarks against the twin's finger.
- :mod:`backend.store`: the SQLite episode store (episodes, steps, datasets,
  calibrations, models, jobs) and its recovery after a crash.
- :mod:`backend.workflows`: the paper's method as programs and headless runs (teach,
  calibrate, force-matched replay, variants, experiments).
- :mod:`backend.jobs`: long work in subprocesses, with progress and cancel.
- :mod:`backend.interop`: datasets out and in (LeRobot v3.0, robomimic, tactile-il).
- :mod:`backend.api`: the HTTP API (FastAPI); :mod:`backend.server`: the assembled
  studio and its serving threads.

May import: ``backend`` and ``sim`` only. ``models`` sits above it (training and
evaluation run as job subprocesses named by module path, never imported here) and
``studio`` above both.
"""
