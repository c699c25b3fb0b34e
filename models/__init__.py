"""Policies, datasets, training and evaluation (DESIGN.md section 8).

Where things are (nothing heavy is imported here):

- :mod:`models.network` - ``PolicyNet``: per-image ResNet-18 (``models.resnet``, torchvision
  parameter names) -> 1x1 conv to keypoints -> spatial soft-argmax (``models.keypoints``);
  pose MLPs; fused MLP; 7 outputs (6-DoF tool delta + mode) or 6. ``models.spec.PolicySpec``
  describes one; ``models.pretrained`` finds ImageNet weights.
- :mod:`models.observations` - the observation keys ``wrist_rgb``, ``sts_rgb``, ``rel_pose``,
  ``prev_rel_poses`` and named sets; :mod:`models.poses` - relative poses (wxyz).
- :mod:`models.profiles` - training profiles by name (``paper``, ``cpu-small``).
- :mod:`models.episodes`, :mod:`models.dataset` - episodes -> cached samples;
  :mod:`models.store_data` - the same from the episode store.
- :mod:`models.trainer` - the loop, checkpoints (:mod:`models.checkpoint`), resume.
- :mod:`models.policy` - ``Policy.act(obs) -> (7,)`` for rollouts;
  :mod:`models.evaluate` - rollouts on the twin, stored as episodes.
- Jobs: ``python -m models.train_job`` / ``python -m models.eval_job`` (harness: ``backend.jobs.harness``);
  CLI: ``sts-studio train``, ``sts-studio eval``, ``sts-studio bench train``.

May import: ``models``, ``backend`` (the store, the rig, the STS pipeline) and ``sim``;
never ``studio``.
"""
