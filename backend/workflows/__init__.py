"""The paper's method as programs over a robot backend (DESIGN.md sections 1, 3, 6).

- :mod:`.session`: a robot plus the STS pipeline, stepped together, and a recorder;
- :mod:`.teach`: kinesthetic demos (freedrive, tactile, recording past a threshold);
- :mod:`.calibration_fit`: the per-axis fits F~ = A e + b and their inverse;
- :mod:`.calibration_run`: the autonomous calibration run;
- :mod:`.force_matching`: replay poses x_rep = x_raw (+) A^-1 (F~_raw - b);
- :mod:`.replay`: replays with mode-switch labels, and dataset variants;
- :mod:`.experiment`: ``sts-studio experiment replay-fm``;
- :mod:`.store_bench`, :mod:`.codec_bench`: ``sts-studio bench store`` and ``bench codecs``
  (the store's speed and size, and the frame codecs measured on recorded twin episodes).

Programs are generators that yield once per control period, so the rig thread can
interleave them with its own work and the headless CLI can simply exhaust them.
"""
