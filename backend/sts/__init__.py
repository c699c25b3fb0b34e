"""STS processing: tactile frames -> markers -> tracked displacements -> unscaled wrench F~.

One pipeline for the simulated sensor and real STS recordings (DESIGN.md section 5):

- :mod:`backend.sts.config`: :class:`StsConfig`, per-sensor settings (JSON round-trip), presets;
- :mod:`backend.sts.markers`: frame checks, homography warp, dot detection;
- :mod:`backend.sts.depth`: per-marker depth from the dots' spacing (distance to the medial axis);
- :mod:`backend.sts.tracker`: reference, dead-band, tracking, outlier rejection, low-pass;
- :mod:`backend.sts.wrench`: F~ = (Fx, Fy, Fz, tau_z) and the contact flag;
- :mod:`backend.sts.processor`: :class:`StsProcessor`, the per-frame entry point;
- :mod:`backend.sts.statistics`: how far the markers move, per frame and over frames;
  :mod:`backend.sts.stream`: those figures for a recorded stream, processed as the rig does;
- :mod:`backend.sts.analyze`: ``sts-studio sts analyze``;
- ``sts-studio bench sensor`` (speed and F~ fidelity over the calibration run's own
  motions) lives one room up, in :mod:`backend.workflows.sensor_bench`.

This package file imports nothing heavy so the command table stays fast to load.
"""
