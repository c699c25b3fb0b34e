"""LeRobotDataset v3.0 out and back: the layout a LeRobot user loads, and a lossless
round trip of everything but the frames (which come back through the video codec)."""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path

import av
import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from interop_helpers import episodes_of, frames, signals

from backend import store as st
from backend.interop import lerobot_layout as L
from backend.interop.errors import NotTheFormat, OutputExists, UnknownDataset
from backend.interop.lerobot_export import export_lerobot
from backend.interop.lerobot_import import import_lerobot
from backend.interop.stats import STAT_NAMES
from backend.interop.video import psnr, video_info


def decode_all(path: Path) -> Iterator[np.ndarray]:
    """Every frame of the file in order, as (H, W, 3) uint8 RGB (PyAV, no seeking)."""
    with av.open(str(path)) as container:
        stream = container.streams.video[0]
        stream.thread_count = 1
        for frame in container.decode(stream):
            yield frame.to_ndarray(format="rgb24")


@pytest.fixture(scope="module")
def exported(tmp_path_factory: pytest.TempPathFactory, twin_data: Path) -> Path:
    s = st.Store.open_in(twin_data)
    try:
        return export_lerobot(s, dataset="demos", out=tmp_path_factory.mktemp("lr") / "demos").path
    finally:
        s.close()


def test_meta_has_every_field_of_the_v3_layout(exported: Path, store: st.Store) -> None:
    ids = st.resolve_dataset(store, name="demos")
    lengths = [st.get_episode(store, episode_id=i).step_count for i in ids]
    info = json.loads((exported / "meta/info.json").read_text())
    assert info["codebase_version"] == "v3.0" and info["fps"] == 10
    assert info["total_episodes"] == 3 and info["total_frames"] == sum(lengths)
    assert info["total_tasks"] == 1 and info["splits"] == {"train": "0:3"}
    assert info["data_path"] == "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
    assert (
        info["video_path"] == "videos/{video_key}/chunk-{chunk_index:03d}/file-{file_index:03d}.mp4"
    )
    assert info["chunks_size"] == 1000 and info["data_files_size_in_mb"] > 0
    features = info["features"]
    for key in ("observation.images.wrist", "observation.images.sts"):
        f = features[key]
        assert f["dtype"] == "video" and f["shape"] == [120, 212, 3]
        assert f["names"] == ["height", "width", "channels"]
        assert f["info"]["video.codec"] == "av1" and f["info"]["video.fps"] == 10
    assert (
        len(features["observation.state"]["names"])
        == features["observation.state"]["shape"][0]
        == 56
    )
    assert features["action"]["names"] == ["dx", "dy", "dz", "rx", "ry", "rz", "mode"]
    for name in ("timestamp", "frame_index", "episode_index", "index", "task_index"):
        assert features[name]["shape"] == [1]
    assert all({"dtype", "shape", "names"} <= set(f) for f in features.values())

    tasks = pq.read_table(exported / "meta/tasks.parquet")
    assert tasks.column("task").to_pylist() == ["GlassKnobOpen"]
    assert tasks.column("task_index").to_pylist() == [0]
    assert json.loads(tasks.schema.metadata[b"pandas"])["index_columns"] == ["task"]

    eps = pq.read_table(exported / "meta/episodes/chunk-000/file-000.parquet").to_pylist()
    assert [e["length"] for e in eps] == lengths and [e["tasks"] for e in eps] == [
        ["GlassKnobOpen"]
    ] * 3
    assert [e["dataset_from_index"] for e in eps] == [0, lengths[0], lengths[0] + lengths[1]]
    assert [e["dataset_to_index"] - e["dataset_from_index"] for e in eps] == lengths
    assert [e["studio/kind"] for e in eps] == ["raw", "raw", "replay"]
    assert eps[2]["studio/parent_id"] == eps[0]["studio/episode_id"]
    stats = json.loads((exported / "meta/stats.json").read_text())
    numeric = [k for k, f in features.items() if f["dtype"] not in ("string",) and k in stats]
    assert set(numeric) >= {"observation.state", "action", "observation.images.sts"}
    for key in numeric:
        assert set(STAT_NAMES) <= set(stats[key])
        assert set(STAT_NAMES) <= {
            k.split("/")[-1] for k in eps[0] if k.startswith(f"stats/{key}/")
        }
    assert stats["action"]["count"] == [sum(lengths)]
    assert np.array(stats["observation.images.sts"]["mean"]).shape == (3, 1, 1)
    assert np.all(np.array(stats["action"]["min"]) <= np.array(stats["action"]["q01"]))

    data = pq.read_table(exported / "data/chunk-000/file-000.parquet")
    assert data.column("index").to_pylist() == list(range(sum(lengths)))
    assert data.schema.field("observation.state").type == pa.list_(pa.float32(), 56)
    assert data.schema.field("action").type == pa.list_(pa.float32(), 7)
    assert data.schema.field("studio.measured_pose").type == pa.list_(pa.float64(), 7)
    frame_index = np.array(data.column("frame_index").to_pylist())
    np.testing.assert_allclose(data.column("timestamp").to_numpy(), frame_index / 10, atol=1e-6)
    assert frame_index.tolist() == [k for n in lengths for k in range(n)]


def test_each_video_decodes_to_exactly_the_episode_lengths(exported: Path, store: st.Store) -> None:
    ids = st.resolve_dataset(store, name="demos")
    lengths = [st.get_episode(store, episode_id=i).step_count for i in ids]
    eps = pq.read_table(exported / "meta/episodes/chunk-000/file-000.parquet").to_pylist()
    for camera in ("wrist", "sts"):
        key = f"observation.images.{camera}"
        path = exported / f"videos/{key}/chunk-000/file-000.mp4"
        assert len(list(decode_all(path))) == sum(lengths)
        assert video_info(path)["codec"] == "av1"
        spans = [
            round((e[f"videos/{key}/to_timestamp"] - e[f"videos/{key}/from_timestamp"]) * 10)
            for e in eps
        ]
        assert spans == lengths


def test_round_trip_gives_the_same_episodes(
    exported: Path, store: st.Store, fresh_store: st.Store
) -> None:
    result = import_lerobot(fresh_store, path=exported, dataset="back")
    before, after = episodes_of(store, "demos"), episodes_of(fresh_store, "back")
    assert [e.kind for e in after] == ["raw", "raw", "replay"]
    assert after[2].parent_id == after[0].id  # the replay still points at its raw demo
    report = {}
    for a, b in zip(before, after, strict=True):
        assert signals(store, a.id) == signals(fresh_store, b.id)  # poses, actions, F~ ... exactly
        for field in (
            "task",
            "outcome",
            "failure_reason",
            "seed",
            "start_tool_pose",
            "start_joints",
            "notes",
        ):
            assert getattr(a, field) == getattr(b, field), field
        assert b.labels == [*a.labels, "imported"]
        assert b.settings["imported"]["source_episode_id"] == a.id
        for camera in ("wrist", "sts"):
            db = psnr(frames(store, a.id, camera), frames(fresh_store, b.id, camera))
            report[(a.id, camera)] = db
            assert db > 28.0, (camera, db)  # AV1 at CRF 30: lossy, but the scene is all there
    print("round-trip PSNR (dB):", {k: round(v, 1) for k, v in report.items()})
    assert result.episode_ids == [e.id for e in after]


def test_small_file_limits_roll_data_and_video_over_to_new_files(
    store: st.Store, tmp_path: Path, fresh_store: st.Store
) -> None:
    out = export_lerobot(
        store,
        dataset="demos",
        out=tmp_path / "small",
        codec="h264-lossless",
        data_files_size_mb=1e-6,
        video_files_size_mb=1e-6,
    ).path
    eps = pq.read_table(out / "meta/episodes/chunk-000/file-000.parquet").to_pylist()
    assert [e["data/file_index"] for e in eps] == [0, 1, 2]
    assert [e["videos/observation.images.sts/file_index"] for e in eps] == [0, 1, 2]
    assert all(e["videos/observation.images.sts/from_timestamp"] == 0.0 for e in eps)
    for e in eps:
        assert (out / L.DATA_PATH.format(chunk_index=0, file_index=e["data/file_index"])).is_file()
    assert (
        video_info(out / "videos/observation.images.wrist/chunk-000/file-002.mp4")["codec"]
        == "h264"
    )
    back = import_lerobot(fresh_store, path=out)
    assert back.dataset == "demos-imported"
    for a, b in zip(st.resolve_dataset(store, name="demos"), back.episode_ids, strict=True):
        assert signals(store, a) == signals(fresh_store, b)
        # lossless H.264: the STS frames (stored as PNG) come back bit for bit
        np.testing.assert_array_equal(frames(store, a, "sts"), frames(fresh_store, b, "sts"))


def test_bad_requests_are_refused_before_anything_is_written(
    store: st.Store, tmp_path: Path, exported: Path
) -> None:
    with pytest.raises(UnknownDataset, match="known datasets: demos"):
        export_lerobot(store, dataset="nope", out=tmp_path / "x")
    taken = tmp_path / "taken"
    taken.mkdir()
    (taken / "mine.txt").write_text("keep me")
    with pytest.raises(OutputExists, match="already exists"):
        export_lerobot(store, dataset="demos", out=taken)
    assert [p.name for p in taken.iterdir()] == ["mine.txt"]
    calls = iter(range(100))
    with pytest.raises(st.StoreError, match="cancelled after 1 of 3"):
        export_lerobot(
            store, dataset="demos", out=tmp_path / "half", cancelled=lambda: next(calls) >= 1
        )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["taken"]  # no x, no half
    assert not (tmp_path / "half").exists() and not list(tmp_path.glob(".half*"))


def test_import_refuses_what_is_not_a_studio_lerobot_export(
    tmp_path: Path, fresh_store: st.Store, exported: Path
) -> None:
    with pytest.raises(
        NotTheFormat, match=r"meta/info.json is missing.*expected a folder with meta/info.json"
    ):
        import_lerobot(fresh_store, path=tmp_path)
    other = tmp_path / "v21"
    (other / "meta").mkdir(parents=True)
    (other / "meta/info.json").write_text(json.dumps({"codebase_version": "v2.1", "features": {}}))
    with pytest.raises(NotTheFormat, match=r"codebase_version is 'v2.1', not v3\.x"):
        import_lerobot(fresh_store, path=other)
    st.create_dataset(fresh_store, name="d", episode_ids=[_one_episode(fresh_store)])
    with pytest.raises(st.Conflict, match="already exists"):
        import_lerobot(fresh_store, path=exported, dataset="d")
    assert [e.id for e in st.list_episodes(fresh_store, include_deleted=True).items] == [1]
    assert [d.name for d in st.list_datasets(fresh_store)] == ["d"]


def _one_episode(s: st.Store) -> int:
    ep = st.begin_episode(s, kind="raw", task="GlassKnobOpen")
    st.append_step(
        s,
        episode_id=ep.id,
        t=0.0,
        measured_pose=[0, 0, 0, 1, 0, 0, 0],
        desired_pose=[0, 0, 0, 1, 0, 0, 0],
        sts_mode="visual",
    )
    st.finish_episode(s, episode_id=ep.id)
    return ep.id


def test_the_calibration_travels_with_the_episodes_that_used_it(
    store: st.Store, tmp_path: Path, fresh_store: st.Store
) -> None:
    from backend.interop.episodes import read_episode, write_episode

    source = st.Store.open_in(tmp_path / "with-cal")
    try:
        params = {"matched_axes": ["z"], "z": {"slope": 812.5, "knee": 0.005}}
        cal = st.create_calibration(source, params=params, notes="bench run", activate=True)
        twin = read_episode(store, st.resolve_dataset(store, name="demos")[0])
        meta = {**twin.meta, "calibration_id": cal.id}
        new_id = write_episode(source, twin, meta, provenance={"copied_for": "this test"})
        st.create_dataset(source, name="cal", episode_ids=[new_id])
        out = export_lerobot(source, dataset="cal", out=tmp_path / "cal-lr").path
    finally:
        source.close()
    info = json.loads((out / "meta/info.json").read_text())
    assert info["studio"]["calibrations"] == {str(cal.id): params}
    (ep_id,) = import_lerobot(fresh_store, path=out).episode_ids
    imported = st.get_calibration(
        fresh_store, calibration_id=st.get_episode(fresh_store, episode_id=ep_id).calibration_id
    )
    assert imported.params == params and not imported.active
    assert f"calibration {cal.id} there" in imported.notes
