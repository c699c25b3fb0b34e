"""Episodes through real HTTP against a real SQLite file: record via the rig routes,
filter, page, failed first, label, soft delete and restore; steps and frames."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import cv2
import numpy as np
import pytest
from api_helpers import Served, record, served

from backend.store.images import decode


@pytest.fixture(scope="module")
def s(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Served]:
    with served(tmp_path_factory.mktemp("episodes"), speed=5.0, lease_ttl_s=30.0) as srv:
        assert srv.http.post("/rig/lease", headers=srv.as_client("op")).status_code == 200
        srv.ids = [  # type: ignore[attr-defined]
            record(srv, "op", task="FlatHandleOpen", outcome="success", labels=("demo",))["id"],
            record(srv, "op", task="FlatHandleOpen", outcome="failure", failure_reason="slipped")[
                "id"
            ],
            record(srv, "op", task="GlassKnobOpen", outcome="success", labels=("demo", "keep"))[
                "id"
            ],
            record(srv, "op", kind="rollout", task="GlassKnobOpen", outcome="unknown")["id"],
            record(srv, "op", task="GlassKnobClose", outcome="failure", failure_reason="slammed")[
                "id"
            ],
        ]
        yield srv


def _ids(s: Served, **params) -> list[int]:
    r = s.http.get("/episodes", params=params)
    assert r.status_code == 200, r.text
    return [e["id"] for e in r.json()["items"]]


def test_filters_and_order(s: Served) -> None:
    a, b, c, d, e = s.ids  # type: ignore[attr-defined]
    assert _ids(s) == [e, d, c, b, a]
    assert _ids(s, kind="rollout") == [d]
    assert _ids(s, task="FlatHandleOpen") == [b, a]
    assert _ids(s, outcome="failure") == [e, b]
    assert _ids(s, label="demo") == [c, a]
    assert _ids(s, order="failed_first") == [e, b, d, c, a]
    assert _ids(s, order="oldest", status="complete") == [a, b, c, d, e]


def test_paging_counts_every_match(s: Served) -> None:
    first = s.http.get("/episodes", params={"limit": 2, "order": "oldest"}).json()
    second = s.http.get("/episodes", params={"limit": 2, "offset": 2, "order": "oldest"}).json()
    assert first["total"] == second["total"] == 5
    ids = [x["id"] for x in first["items"] + second["items"]]
    assert ids == s.ids[:4]  # type: ignore[attr-defined]


def test_recorded_episode_has_steps_and_frames(s: Served) -> None:
    a = s.ids[0]  # type: ignore[attr-defined]
    ep = s.http.get(f"/episodes/{a}").json()
    assert ep["status"] == "complete" and ep["step_count"] >= 3 and ep["start_joints"]
    steps = s.http.get(f"/episodes/{a}/steps").json()
    assert len(steps) == ep["step_count"]
    assert steps[0]["frames"] == ["sts", "wrist"] and len(steps[0]["measured_pose"]) == 7
    assert steps[0]["wrench"] is not None and steps[0]["sts_mode"] == "tactile"
    sts = s.http.get(f"/episodes/{a}/frames/0/sts")  # stored as zstd: a browser gets PNG
    assert sts.headers["content-type"] == "image/png" and sts.content[:4] == b"\x89PNG"
    raw = s.http.get(f"/episodes/{a}/frames/0/sts", params={"format": "stored"})
    assert raw.headers["content-type"] == "application/x-sts-frame+zstd"
    shown = cv2.imdecode(np.frombuffer(sts.content, np.uint8), cv2.IMREAD_COLOR)
    np.testing.assert_array_equal(shown[:, :, ::-1], decode(raw.content))  # lossless both
    bad = s.http.get(f"/episodes/{a}/frames/0/sts", params={"format": "gif"})
    assert bad.status_code == 422 and "auto" in bad.text
    wrist = s.http.get(f"/episodes/{a}/frames/0/wrist")
    assert wrist.headers["content-type"] == "image/jpeg"
    as_png = s.http.get(f"/episodes/{a}/frames/0/wrist", params={"format": "png"})
    assert as_png.content[:4] == b"\x89PNG"
    part = s.http.get(f"/episodes/{a}/steps", params={"start": 1, "stop": 2}).json()
    assert [x["index"] for x in part] == [1]


def test_label_annotate_and_review(s: Served) -> None:
    b = s.ids[1]  # type: ignore[attr-defined]
    r = s.http.patch(
        f"/episodes/{b}",
        json={"add_labels": ["slip"], "notes": "finger slid off", "review": True},
    )
    assert r.status_code == 200, r.text
    ep = r.json()
    assert ep["labels"] == ["slip"] and ep["notes"] == "finger slid off" and ep["review"]
    assert ep["failure_reason"] == "slipped"  # untouched fields stay
    assert _ids(s, review=True) == [b]
    r = s.http.patch(f"/episodes/{b}", json={"outcome": "success"})
    assert r.json()["outcome"] == "success" and r.json()["failure_reason"] is None
    r = s.http.patch(f"/episodes/{b}", json={"outcome": "failure", "failure_reason": "slipped"})
    assert r.json()["failure_reason"] == "slipped"


def test_soft_delete_and_restore(s: Served) -> None:
    c = s.ids[2]  # type: ignore[attr-defined]
    assert s.http.delete(f"/episodes/{c}").status_code == 422  # a reason is required
    r = s.http.delete(f"/episodes/{c}", params={"reason": "bad lighting"})
    assert r.status_code == 200 and r.json()["status"] == "deleted"
    assert c not in _ids(s)
    assert _ids(s, status="deleted") == [c]
    again = s.http.delete(f"/episodes/{c}", params={"reason": "twice"})
    assert again.status_code == 409 and "already deleted" in again.json()["detail"]
    r = s.http.post(f"/episodes/{c}/restore")
    assert r.status_code == 200 and r.json()["status"] == "complete"
    assert c in _ids(s)
    assert s.http.post(f"/episodes/{c}/restore").status_code == 409


def test_dataset_from_a_filter_and_export(s: Served) -> None:
    r = s.http.post(
        "/datasets", json={"name": "knob-demos", "filter": {"task": "GlassKnobOpen", "kind": "raw"}}
    )
    assert r.status_code == 201, r.text
    c = s.ids[2]  # type: ignore[attr-defined]
    assert r.json()["episode_ids"] == [c]
    assert s.http.get("/datasets/knob-demos").json()["name"] == "knob-demos"
    dup = s.http.post("/datasets", json={"name": "knob-demos", "episode_ids": [c]})
    assert dup.status_code == 409
    r = s.http.post(f"/episodes/{c}/export", json={"name": "knob-demo"})
    assert r.status_code == 201, r.text
    folder = s.studio.data_dir / r.json()["path"]
    assert (folder / "steps.csv").is_file() and folder.parent == s.studio.data_dir / "exports"


def test_calibrations_and_jobs_read_routes(s: Served) -> None:
    from backend import store as st

    cal = st.create_calibration(
        s.studio.store, params={"scale": [1, 1, 1, 1]}, plots={"fz": _png()}
    )
    listed = s.http.get("/calibrations").json()
    assert [c["id"] for c in listed] == [cal.id] and listed[0]["plot_urls"]
    assert s.http.get("/calibrations/active").status_code == 404
    assert s.http.post(f"/calibrations/{cal.id}/activate").json()["active"]
    assert s.http.get("/calibrations/active").json()["id"] == cal.id
    plot = s.http.get(f"/calibrations/{cal.id}/plots/fz")
    assert plot.headers["content-type"] == "image/png"
    job = st.create_job(s.studio.store, kind="train", config={"epochs": 1})
    assert s.http.get("/jobs").json()["total"] == 1
    assert s.http.post(f"/jobs/{job.id}/cancel").json()["status"] == "cancelled"
    r = s.http.post("/jobs", json={"kind": "train", "config": {}})
    assert r.status_code == 422 and "valid kinds" in r.json()["detail"]


def _png() -> bytes:
    import cv2
    import numpy as np

    return cv2.imencode(".png", np.zeros((4, 4, 3), np.uint8))[1].tobytes()


def test_unknown_ids_are_404_with_a_message(s: Served) -> None:
    for path in (
        "/episodes/999",
        "/episodes/999/steps",
        "/calibrations/999",
        "/jobs/999",
        "/datasets/nope",
        "/episodes/1/frames/999/sts",
    ):
        r = s.http.get(path)
        assert r.status_code == 404, path
        assert "not found" in r.json()["detail"]


def test_data_folder_is_where_everything_is(s: Served, tmp_path: Path) -> None:
    assert (s.studio.data_dir / "studio.db").is_file()


def test_purge_a_deleted_episode_through_http(s: Served) -> None:
    e = record(s, "op", task="FlatHandleOpen", outcome="failure", failure_reason="dropped")["id"]
    usage = s.http.get("/store").json()
    assert usage["file_bytes"] > 0 and usage["purgeable"] == 0
    assert usage["data_folder"]["studio.db"] == usage["file_bytes"]
    r = s.http.post("/store/purge", json={"episode_ids": [e], "confirm": True})
    assert r.status_code == 409 and "not deleted" in r.json()["detail"]
    s.http.delete(f"/episodes/{e}", params={"reason": "dropped the knob"})
    listed = s.http.post("/store/purge", json={"episode_ids": [e]}).json()  # no confirm
    assert [c["id"] for c in listed["candidates"]] == [e] and listed["purged"] == []
    assert listed["frame_bytes"] > 0
    assert len(s.http.get(f"/episodes/{e}/steps").json()) > 0  # nothing removed yet
    done = s.http.post("/store/purge", json={"episode_ids": [e], "confirm": True}).json()
    assert done["purged"] == [e] and done["reusable_bytes"] >= listed["frame_bytes"]
    gone = s.http.get(f"/episodes/{e}/steps")
    assert gone.status_code == 410 and "was purged" in gone.json()["detail"]
    assert s.http.get(f"/episodes/{e}/frames/0/sts").status_code == 410
    ep = s.http.get(f"/episodes/{e}").json()
    assert ep["purged_at"] and ep["deleted_at"] and ep["failure_reason"] == "dropped"
    assert s.http.post(f"/episodes/{e}/restore").status_code == 409
    bad = s.http.post("/store/purge", json={"older_than_days": -1})
    assert bad.status_code == 422
    assert s.http.get("/store").json()["purged"] == 1
    v = s.http.post("/store/vacuum")
    assert v.status_code == 200, v.text
    assert v.json()["file_bytes_after"] < v.json()["file_bytes_before"]

    b = s.http.post("/store/backup", json={"name": "before-upgrade"})
    assert b.status_code == 201, b.text
    assert b.json()["path"] == "backups/before-upgrade.db" and b.json()["episodes"] >= 1
    assert (s.studio.data_dir / "backups" / "before-upgrade.db").stat().st_size > 0
    again = s.http.post("/store/backup", json={"name": "before-upgrade"})
    assert again.status_code == 409 and "already exists" in again.json()["detail"]
    assert s.http.post("/store/backup", json={"name": "../x"}).status_code == 422
