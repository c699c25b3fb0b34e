"""tactile-il folders in: episodes whose poses and actions match the folder's, with their
provenance, and pickles that hold anything but plain data refused before anything runs."""

from __future__ import annotations

import pickle
from pathlib import Path

import numpy as np
import pytest
from interop_helpers import episodes_of, frames
from tactile_il_fixture import RunsCode, transitions, write_folder

from backend import store as st
from backend.interop.errors import NotTheFormat, UnsafePickle
from backend.interop.lerobot_import import import_lerobot
from backend.interop.tactile_il import import_tactile_il
from models.store_data import step_records


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory, twin_data: Path) -> tuple[Path, list]:
    s = st.Store.open_in(twin_data)
    try:
        ids = st.resolve_dataset(s, name="demos")
        episodes = [transitions(s, i) for i in ids[:2]]
    finally:
        s.close()
    return write_folder(tmp_path_factory.mktemp("til") / "knob-demos", episodes), episodes


def test_a_folder_imports_to_episodes_whose_poses_and_actions_match(
    folder, fresh_store: st.Store
) -> None:
    root, episodes = folder
    result = import_tactile_il(fresh_store, path=root)
    assert result.dataset == "tactile-il-knob-demos"
    imported = episodes_of(fresh_store, result.dataset)
    assert len(imported) == 2
    for ep, trs in zip(imported, episodes, strict=True):
        steps = st.get_steps(fresh_store, episode_id=ep.id, images=True)
        assert len(steps) == len(trs) + 1 and ep.kind == "raw" and ep.task == "GlassKnobOpen"
        first = trs[0][0]["pose"]
        assert ep.start_tool_pose == [*first[:3], first[6], *first[3:6]]  # xyzw -> wxyz
        for k, (obs, action, nxt) in enumerate(trs):
            assert steps[k + 1].action == action.tolist()  # all 7 values, exactly
            want = nxt["pose"]
            np.testing.assert_allclose(
                steps[k + 1].measured_pose, [*want[:3], want[6], *want[3:6]], atol=1e-12
            )
            assert steps[k + 1].joints == nxt["joint_pos"].tolist()
            assert steps[k + 1].mode_label == ("tactile" if action[6] > 0 else "visual")
            np.testing.assert_array_equal(
                steps[k].images["sts"], obs["sts_raw_image"]
            )  # PNG: lossless
        assert steps[0].action is None and steps[0].mode_label is None
        # what training sees: the folder's (observation, action) pairs
        records = step_records(st.get_steps(fresh_store, episode_id=ep.id))
        for rec, (_obs, action, _nxt) in zip(records, trs, strict=False):
            np.testing.assert_allclose(rec.action, action[:6], atol=1e-6)
            assert rec.mode_label == (1.0 if action[6] > 0 else -1.0)
        imported_from = ep.settings["imported"]
        assert imported_from["format"] == "tactile-il" and len(imported_from["sha256"]) == 64
        assert imported_from["dataset_parameters"]["sts_mode"] == "switch"
        assert {"imported", "tactile-il"} <= set(ep.labels)
    assert imported[1].settings["imported"]["file"] == "001.pkl.gz"
    wrist = frames(fresh_store, imported[0].id, "wrist")
    assert wrist.shape[0] == len(episodes[0]) + 1


def test_a_pickle_holding_more_than_plain_data_is_refused_and_never_run(
    tmp_path: Path, fresh_store: st.Store, folder
) -> None:
    _root, episodes = folder
    marker = tmp_path / "ran"
    root = write_folder(tmp_path / "hostile", [episodes[0]])
    evil = list(episodes[1])
    evil[2] = (evil[2][0], evil[2][1], {"pose": RunsCode(marker)})
    (root / "001.pkl").write_bytes(pickle.dumps(evil))
    with pytest.raises(UnsafePickle, match=r"refused to unpickle posix\.system; only plain data"):
        import_tactile_il(fresh_store, path=root)
    assert not marker.exists()
    assert st.list_episodes(fresh_store, include_deleted=True).total == 0 and not st.list_datasets(
        fresh_store
    )


def test_a_folder_that_is_not_tactile_il_names_what_was_expected(
    tmp_path: Path, fresh_store: st.Store, folder
) -> None:
    root, episodes = folder
    with pytest.raises(
        NotTheFormat, match=r"dataset_parameters\.json is missing; expected a folder with"
    ):
        import_tactile_il(fresh_store, path=tmp_path)
    with pytest.raises(NotTheFormat, match=r"meta/info\.json is missing"):
        import_lerobot(fresh_store, path=root)
    bad = write_folder(
        tmp_path / "short-actions",
        [episodes[0], [(episodes[1][0][0], np.zeros(6), episodes[1][0][2])]],
    )
    with pytest.raises(NotTheFormat, match=r"transition 0's action has shape \(6,\)"):
        import_tactile_il(fresh_store, path=bad)
    wrong = write_folder(
        tmp_path / "no-joints", [[({"pose": episodes[0][0][0]["pose"]}, episodes[0][0][1], {})]]
    )
    with pytest.raises(
        NotTheFormat, match=r"none of \('prev_pose', 'prev_poses'\) \(keys: \['pose'\]\)"
    ):
        import_tactile_il(fresh_store, path=wrong)
    assert (
        st.list_episodes(fresh_store, include_deleted=True).total == 0
    )  # parsed first, nothing written
