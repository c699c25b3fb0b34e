"""Datasets read from a real store file."""

from __future__ import annotations

import numpy as np
import pytest
from models_store_helpers import make_dataset, record_episodes, without_start

from backend import store as st
from models.dataset import build_dataset
from models.errors import DatasetError
from models.observations import ALL_KEYS
from models.store_data import load_store_dataset
from models.synthetic import make_episodes


@pytest.fixture
def store(tmp_path):
    s = st.Store.open(tmp_path / "data" / st.DEFAULT_FILE_NAME, wrist_format="png")
    yield s
    s.close()


def test_store_dataset_gives_the_same_samples_as_the_episodes(store):
    eps = make_episodes(n_episodes=3, steps=5, width=32, height=24)
    ids = record_episodes(store, eps)
    extra = record_episodes(store, make_episodes(n_episodes=1, steps=3, width=32, height=24))
    make_dataset(store, "demos", [*ids, *extra])
    st.delete_episode(store, episode_id=extra[0], reason="operator slipped")
    ds, info = load_store_dataset(store, "demos", ALL_KEYS, image_size=(32, 24))
    assert info.episode_ids == ids and ds.episode_ids == ids  # the deleted one is left out
    ref = build_dataset(without_start(eps), ALL_KEYS, image_size=(32, 24))
    assert ds.has_mode and ds.targets.shape == ref.targets.shape == (9, 7)
    np.testing.assert_allclose(ds.targets.numpy(), ref.targets.numpy(), atol=1e-6)
    np.testing.assert_allclose(ds.rel_pose.numpy(), ref.rel_pose.numpy(), atol=1e-6)
    assert np.array_equal(ds.images["sts_rgb"].numpy(), ref.images["sts_rgb"].numpy())
    np.testing.assert_allclose(ds.prev_rel_poses.numpy(), ref.prev_rel_poses.numpy(), atol=1e-6)
    ds2, _ = load_store_dataset(store, "demos", ("rel_pose",), (32, 24), max_episodes=1)
    assert ds2.episode_ids == ids[:1]


def test_missing_or_empty_store_dataset_is_refused(store):
    ids = record_episodes(store, make_episodes(n_episodes=1, steps=3, width=32, height=24))
    make_dataset(store, "gone", ids)
    st.delete_episode(store, episode_id=ids[0], reason="bad demo")
    with pytest.raises(DatasetError, match="known datasets: gone"):
        load_store_dataset(store, "nope", ("rel_pose",), (32, 24))
    with pytest.raises(DatasetError, match="no usable episodes"):
        load_store_dataset(store, "gone", ("rel_pose",), (32, 24))
    ep = st.begin_episode(store, kind="raw", task="FlatHandleOpen")
    st.finish_episode(store, episode_id=ep.id)
    make_dataset(store, "stepless", [ep.id])
    with pytest.raises(DatasetError, match="no usable episodes"):
        load_store_dataset(store, "stepless", ("rel_pose",), (32, 24))


def test_actions_pair_with_the_frame_they_were_chosen_from(store):
    """The rig stores each step after its period; the mode switch must be learned from the
    last visual frame, not from the first tactile one."""
    pose = [0.5, 0.0, 0.4, 1.0, 0.0, 0.0, 0.0]
    ep = st.begin_episode(store, kind="raw", task="FlatHandleOpen", start_tool_pose=pose)
    modes = ["visual", "visual", "tactile", "tactile"]
    for k, mode in enumerate(modes):
        frame = np.full((24, 32, 3), 40 * k, np.uint8)
        st.append_step(
            store,
            episode_id=ep.id,
            t=0.1 * k,
            measured_pose=pose,
            desired_pose=pose,
            action=[0.001 * k, 0, 0, 0, 0, 0],
            sts_mode=mode,
            mode_label=mode,
            images={"sts": frame},
        )
    st.finish_episode(store, episode_id=ep.id)
    make_dataset(store, "switch", [ep.id])
    ds, _ = load_store_dataset(store, "switch", ("sts_rgb",), (32, 24))
    assert len(ds) == 3  # the first action came from the unrecorded start frame
    frames = ds.images["sts_rgb"][:, 0, 0, 0].tolist()
    assert frames == [0, 40, 80]  # observations: stored steps 0, 1, 2
    np.testing.assert_allclose(ds.targets[:, 0].numpy(), [0.001, 0.002, 0.003], atol=1e-7)
    assert ds.targets[:, 6].tolist() == [-1.0, 1.0, 1.0]  # switch chosen from a visual frame
