"""The top layer: the ``sts-studio`` command line and the browser UI.

- :mod:`studio.cli`: assembles every package's command rows (``*.commands``) into one
  command line; options come from each command's typed config (:mod:`studio.cli_options`).
- :mod:`studio.serve`: ``sts-studio serve`` (rig, HTTP API and UI in one process).
- :mod:`studio.ui`: the viser web UI and its panels.
- :mod:`studio.job_checks`: the job launchers the UI and ``POST /jobs`` offer, checked.

May import: everything (``backend``, ``models``, ``sim``); nothing imports it.
"""
