"""robomimic hdf5: read back with plain h5py, the file holds the store's arrays."""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
import pytest
from interop_helpers import frames

from backend import store as st
from backend.interop.errors import OutputExists, UnknownDataset
from backend.interop.robomimic import export_robomimic
from sim.transforms import relative_pose

MODE = {"tactile": 1.0, "visual": -1.0}


def test_the_file_reads_back_with_h5py_to_the_same_arrays(store: st.Store, tmp_path: Path) -> None:
    out = export_robomimic(
        store, dataset="demos", out=tmp_path / "demos.hdf5", valid_fraction=0.34
    ).path
    ids = st.resolve_dataset(store, name="demos")
    with h5py.File(out, "r") as f:
        demos = sorted(f["data"], key=lambda n: int(n.split("_")[1]))
        assert demos == ["demo_0", "demo_1", "demo_2"]
        assert f["data"].attrs["total"] == sum(f[f"data/{d}"].attrs["num_samples"] for d in demos)
        env = json.loads(f["data"].attrs["env_args"])
        assert (
            env["env_kwargs"]["tasks"] == ["GlassKnobOpen"] and env["studio"]["dataset"] == "demos"
        )
        train = [n.decode() for n in f["mask/train"][:]]
        valid = [n.decode() for n in f["mask/valid"][:]]
        assert (
            sorted(train + valid, key=lambda n: int(n.split("_")[1])) == demos and len(valid) == 1
        )
        for name, episode_id in zip(demos, ids, strict=True):
            g = f[f"data/{name}"]
            ep = st.get_episode(store, episode_id=episode_id)
            steps = st.get_steps(store, episode_id=episode_id)
            n = len(steps) - 1
            assert g.attrs["num_samples"] == n and g.attrs["episode_id"] == episode_id
            assert g.attrs["kind"] == ep.kind and g.attrs["outcome"] == ep.outcome
            # sample k: step k's observation, the command taken from it (step k+1's), step k+1
            want_actions = [
                [*(s.action[:6] if s.action else [0.0] * 6), MODE[s.mode_label or s.sts_mode]]
                for s in steps[1:]
            ]
            np.testing.assert_allclose(g["actions"][:], want_actions, rtol=0, atol=1e-6)
            poses = np.array([s.measured_pose for s in steps])
            np.testing.assert_allclose(g["obs/tool_pose"][:], poses[:-1], atol=1e-6)
            np.testing.assert_allclose(g["next_obs/tool_pose"][:], poses[1:], atol=1e-6)
            start = ep.start_tool_pose
            np.testing.assert_allclose(
                g["obs/rel_pose"][3], relative_pose(start, poses[3]), atol=1e-6
            )
            np.testing.assert_allclose(g["obs/prev_rel_poses"][3][:7], g["obs/rel_pose"][2], atol=0)
            wrench = np.array([s.wrench or [0.0] * 4 for s in steps])
            np.testing.assert_allclose(g["obs/tactile_wrench"][:], wrench[:-1], atol=1e-5)
            for camera in ("wrist", "sts"):
                stored = frames(store, episode_id, camera)
                np.testing.assert_array_equal(g[f"obs/{camera}_rgb"][:], stored[:-1])
                np.testing.assert_array_equal(g[f"next_obs/{camera}_rgb"][:], stored[1:])
            assert g["dones"][:].tolist() == [0] * (n - 1) + [1]
            assert g["rewards"][-1] == (1.0 if ep.outcome == "success" else 0.0)


def test_an_existing_file_or_unknown_dataset_is_refused(store: st.Store, tmp_path: Path) -> None:
    taken = tmp_path / "taken.hdf5"
    taken.write_bytes(b"not mine to overwrite")
    with pytest.raises(OutputExists):
        export_robomimic(store, dataset="demos", out=taken)
    assert taken.read_bytes() == b"not mine to overwrite"
    with pytest.raises(UnknownDataset, match="'nope' not found; known datasets: demos"):
        export_robomimic(store, dataset="nope", out=tmp_path / "new.hdf5")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["taken.hdf5"]
