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
- :mod:`backend.sts.sweeps`: scripted press / shear / twist sweeps of the twin's finger
  against a fixed object (:mod:`sim.contact_bench`), processed by the pipeline;
  :mod:`backend.sts.sensor_bench`: ``sts-studio bench sensor`` (speed and F~ fidelity).

This package file imports nothing heavy so the command table stays fast to load.
"""
