"""Exporting an episode gives a folder a user can open without the studio."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import cv2
import numpy as np
import pytest
from store_helpers import record, sts_image

from backend import store as st


def test_export_writes_frames_signals_and_the_episode_row(store: st.Store, tmp_path: Path) -> None:
    ep = record(store, steps=3, labels=["keep"])
    data = tmp_path / "data"
    folder = st.export_episode(store, episode_id=ep.id, data_dir=data)
    assert folder == (data / "exports" / f"episode-{ep.id:06d}").resolve()

    meta = json.loads((folder / "episode.json").read_text())
    assert meta["episode"]["id"] == ep.id and meta["episode"]["labels"] == ["keep"]
    assert meta["frames"] == {"wrist": 3, "sts": 3}

    with (folder / "steps.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert [r["index"] for r in rows] == ["0", "1", "2"]
    assert float(rows[2]["F_Fy"]) == pytest.approx(0.2) and rows[1]["sts_mode"] == "tactile"
    assert float(rows[0]["measured_x"]) == 0.5 and rows[0]["action_6"] == "1.0"
    assert json.loads(rows[1]["ground_truth"])["contact"] is True

    assert sorted(p.name for p in (folder / "frames" / "sts").iterdir()) == [
        "000000.png",
        "000001.png",
        "000002.png",
    ]
    png = cv2.imread(str(folder / "frames" / "sts" / "000002.png"))
    np.testing.assert_array_equal(cv2.cvtColor(png, cv2.COLOR_BGR2RGB), sts_image(2))
    jpg = cv2.imread(str(folder / "frames" / "wrist" / "000001.jpg"))
    assert jpg.shape == (120, 212, 3)


def test_export_refuses_names_outside_the_data_folder_and_existing_folders(
    store: st.Store, tmp_path: Path
) -> None:
    ep = record(store, steps=1, images=False)
    data = tmp_path / "data"
    with pytest.raises(st.InvalidValue, match="not a valid name"):
        st.export_episode(store, episode_id=ep.id, data_dir=data, name="../../etc")
    st.export_episode(store, episode_id=ep.id, data_dir=data, name="mine")
    with pytest.raises(st.Conflict, match="already exists"):
        st.export_episode(store, episode_id=ep.id, data_dir=data, name="mine")
    assert st.export_episode(store, episode_id=ep.id, data_dir=data, name="mine", overwrite=True)
    with pytest.raises(st.NotFound, match="episode 77"):
        st.export_episode(store, episode_id=77, data_dir=data)
