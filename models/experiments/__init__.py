"""The paper's policy experiments as data: a grid of train-and-evaluate cells.

- :mod:`.spec`: the experiment spec (a TOML/JSON file or flags) and its presets;
- :mod:`.data`: the demos, calibration and replays every cell shares, made once;
- :mod:`.cell_job`: one cell (train, then evaluate) as a job of the job system;
- :mod:`.executors`: the cells run by a local pool of job processes or by Ray tasks;
- :mod:`.run`: an experiment from spec to report, resumable;
- :mod:`.report`: success per cell over seeds, the paper's comparisons, figures.
"""
