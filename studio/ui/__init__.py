"""The browser UI (viser): live view, teach, replay, calibrate, train, evaluate, review.

:func:`studio.ui.service.create_service` is what ``sts-studio serve`` starts (its
SERVICES hook): a viser server on ``--ui-port`` driving the rig in-process. Modules:

- ``app``: the viser server, the shared live view and 3-D scene, the 10 Hz UI loop;
- ``session``: one browser tab (client id label, its own lease token, queued commands,
  notifications);
- ``hand``: the tab's own hand handle (acts only for the lease holder);
- ``protocols``: what each part needs of the one that creates it (studio, app, session),
  so the modules import one way only;
- ``forms``: inline form errors and validators;
- ``live``, ``arm_view``, ``control``: the live panel, the 3-D twin, the lease bar;
- ``teach``, ``replay``, ``calibrate``, ``train``, ``evaluate``, ``review``: the tabs
  (``jobs_view``: what Train and Evaluate share);
- ``bench``: the server-side UI update time per tick (for ``sts-studio bench ui``).

Conventions: the 3-D view's world is the robot base frame (m), quaternions wxyz; the
only per-tick work is in the UI loop (:mod:`studio.ui.app`), batched in
``server.atomic()``; viser callbacks only queue rig commands or read/write the store.
"""
