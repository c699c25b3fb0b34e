"""The bottom layer: the MuJoCo twin of the rig, and the small foundation every layer shares.

Foundation (standard library and NumPy only, imported by every layer):

- :mod:`sim.configs`: :class:`~sim.configs.ConfigError` and the ``sts-studio`` command rows;
- :mod:`sim.contract`: the data contract (STS modes, camera names and image sizes, the
  action layout and per-step caps, pose conventions);
- :mod:`sim.transforms`: quaternions (wxyz) and poses, the one implementation.

The twin (DESIGN.md section 3): :mod:`sim.scene` (the MJCF), :mod:`sim.twin` (``Twin``:
one MjModel/MjData under Cartesian impedance control, with :mod:`sim.start_pose`,
:mod:`sim.hand`, :mod:`sim.contact`, :mod:`sim.cabinet`, :mod:`sim.controller`,
:mod:`sim.ik`), :mod:`sim.tasks` (the four tasks and their success checks),
:mod:`sim.sts` (the simulated STS sensor), :mod:`sim.demonstrator` (scripted teaching),
:mod:`sim.env` (a gym-like wrapper), :mod:`sim.physics_domain` (the uncertain physics),
:mod:`sim.fuzz` (random and adversarial policies against the twin), :mod:`sim.errors`.

World frame: z up. Tool frame: the STS membrane (site ``tool``, +z out of the
membrane). Units: m, rad, N, Nm, s.

May import: ``sim`` only; ``backend``, ``models`` and ``studio`` sit above it.
"""
