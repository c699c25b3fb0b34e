"""Episodes -> samples: targets, pose inputs, limits and refusals."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from models.dataset import build_dataset
from models.episodes import EpisodeRecord
from models.errors import DatasetError
from models.observations import ALL_KEYS
from models.poses import PoseHistory
from models.synthetic import make_episodes
from sim.transforms import relative_pose


def test_samples_hold_actions_mode_labels_and_relative_poses():
    eps = make_episodes(n_episodes=3, steps=6, width=40, height=24)
    ds = build_dataset(eps, ALL_KEYS, image_size=(20, 12))
    assert len(ds) == 3 * 5  # the last step of each episode has no command
    assert ds.has_mode and ds.targets.shape == (15, 7)
    assert set(ds.targets[:, 6].tolist()) == {-1.0, 1.0}
    assert ds.images["wrist_rgb"].shape == (15, 3, 12, 20)
    assert ds.images["sts_rgb"].dtype == torch.uint8
    np.testing.assert_allclose(ds.rel_pose[0].numpy(), [0, 0, 0, 1, 0, 0, 0], atol=1e-6)
    # the previous poses of step 2 are steps 1, 0, then the start repeated
    np.testing.assert_allclose(ds.prev_rel_poses[2, 0], ds.rel_pose[1], atol=1e-6)
    np.testing.assert_allclose(ds.prev_rel_poses[2, 1], ds.rel_pose[0], atol=1e-6)
    np.testing.assert_allclose(ds.prev_rel_poses[2, 4], ds.rel_pose[0], atol=1e-6)
    obs, target = ds.batch(torch.tensor([0, 4]))
    assert set(obs) == set(ALL_KEYS) and target.shape == (2, 7)


def test_rollout_pose_history_matches_the_dataset_inputs():
    ep = make_episodes(n_episodes=1, steps=8, width=16, height=8)[0]
    ds = build_dataset([ep], ("rel_pose", "prev_rel_poses"))
    hist = PoseHistory(ep.start_pose)
    for t in range(7):
        rel, prev = hist.observe(ep.steps[t].pose)
        np.testing.assert_allclose(rel, ds.rel_pose[t].numpy(), atol=1e-6)
        np.testing.assert_allclose(prev, ds.prev_rel_poses[t].numpy(), atol=1e-6)


def test_relative_pose_is_expressed_in_the_start_frame():
    yaw90 = np.array([np.cos(np.pi / 4), 0, 0, np.sin(np.pi / 4)])
    start = np.concatenate([[1.0, 2.0, 3.0], yaw90])
    moved = np.concatenate([[1.0, 2.5, 3.0], yaw90])  # +0.5 m world y = +0.5 m start-frame x
    np.testing.assert_allclose(relative_pose(start, moved), [0.5, 0, 0, 1, 0, 0, 0], atol=1e-6)


def test_no_mode_switching_gives_six_targets_and_the_fixed_mode():
    eps = make_episodes(n_episodes=2, steps=4, width=16, height=8, mode_switching=False)
    ds = build_dataset(eps, ("sts_rgb",), image_size=(16, 8))
    assert not ds.has_mode and ds.targets.shape[1] == 6 and ds.fixed_mode == 1.0


def test_first_n_episodes_only():
    eps = make_episodes(n_episodes=5, steps=4, width=16, height=8)
    ds = build_dataset(eps, ("rel_pose",), max_episodes=2)
    assert ds.episode_ids == [0, 1] and len(ds) == 6


def test_empty_dataset_is_refused_with_the_reason():
    with pytest.raises(DatasetError, match="no usable episodes"):
        build_dataset([], ("rel_pose",), name="door-demos")
    no_steps = EpisodeRecord(episode_id=7, steps=[])
    with pytest.raises(DatasetError, match="7: no steps"):
        build_dataset([no_steps], ("rel_pose",))
    ep = make_episodes(n_episodes=1, steps=3, width=16, height=8)[0]
    for step in ep.steps:
        step.wrist_rgb = None
    with pytest.raises(DatasetError, match="without wrist_rgb"):
        build_dataset([ep], ("wrist_rgb",))
    assert len(build_dataset([ep], ("sts_rgb",), image_size=(16, 8))) == 2  # other images fine


def test_encoded_png_images_are_decoded_as_rgb():
    import cv2

    ep = make_episodes(n_episodes=1, steps=2, width=16, height=8)[0]
    rgb = ep.steps[0].sts_rgb.copy()
    ok, png = cv2.imencode(".png", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
    assert ok
    ep.steps[0].sts_rgb = png.tobytes()
    ds = build_dataset([ep], ("sts_rgb",), image_size=(16, 8))
    np.testing.assert_array_equal(ds.images["sts_rgb"][0].permute(1, 2, 0).numpy(), rgb)
