"""Every documented route answers garbage with a 4xx and a message, never a 5xx, and
garbage changes nothing: walks the OpenAPI spec and sends bad path parameters, bad
query values, malformed JSON, wrong types and traversal attempts to each route."""

from __future__ import annotations

import re
from collections.abc import Iterator

import pytest
from api_helpers import Served, record, served

BAD_PATH_VALUES = ("abc", "-1", "0", "99999999999999999999999", "..%2F..%2Fetc%2Fpasswd", "%00")
BAD_BODIES: tuple[bytes, ...] = (
    b"{not json",
    b"[]",
    b"null",
    b'"text"',
    b"123",
    b'{"delta": "x", "pos": {"a": 1}, "quat": [null], "on": "yes", "mode": 3, "task": [],'
    b' "seed": "1", "name": "../../etc", "kind": 5, "reason": 7, "outcome": "maybe",'
    b' "q": [1e999], "labels": "x", "episode_ids": ["a"], "config": [], "review": "no"}',
    b"\xff\xfe\xfa",
    b'{"name": "big", "episode_ids": [100000000000000000000000000000], "kind": "raw",'
    b' "seed": 100000000000000000000000000000, "parent_id": 100000000000000000000000000000,'
    b' "calibration_id": 100000000000000000000000000000, "settings": {"a": Infinity}}',
    b'{"kind": "raw", "settings": {"a": NaN}, "labels": ["' + b"x" * 100 + b'"]}',
    b'{"' + b"a" * 10_000 + b'": 1}',
)
BAD_QUERIES = (
    {"limit": "-5", "offset": "x", "order": "random", "kind": "../x"},
    {"start": "-1", "stop": "x", "format": "gif", "images": "bmp", "reason": ""},
    {"status": "'; DROP TABLE episodes; --", "review": "perhaps", "parent_id": "x"},
)
HEADERS = ({"X-Client-Id": "holder"}, {"X-Client-Id": "../../etc/passwd"}, {})


@pytest.fixture(scope="module")
def s(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Served]:
    with served(tmp_path_factory.mktemp("garbage"), speed=5.0, lease_ttl_s=60.0) as srv:
        srv.http.post("/rig/lease", headers={"X-Client-Id": "holder"})
        record(srv, "holder", labels=("keep",))
        yield srv


def _routes(s: Served) -> list[tuple[str, str, dict]]:
    spec = s.http.get("/openapi.json").json()
    out = []
    for path, methods in spec["paths"].items():
        for method, op in methods.items():
            out.append((method.upper(), path, op))
    return out


def _fill(path: str, value: str) -> str:
    return re.sub(r"\{[^}]+\}", value, path)


def _needs_client(op: dict) -> bool:
    return any(p.get("name") == "x-client-id" for p in op.get("parameters", []))


def _fingerprint(s: Served) -> tuple:
    page = s.http.get("/episodes", params={"include_deleted": True}).json()
    episodes = [
        (e["id"], e["status"], e["outcome"], tuple(e["labels"]), e["notes"]) for e in page["items"]
    ]
    state = s.http.get("/rig/state", params={"fresh": True}).json()
    rig = (
        state["lease"]["holder"],
        tuple(round(x, 9) for x in state["desired_pos"]),
        state["freedrive"],
        state["sts_mode"],
        state["task"],
        state["recording"],
        state["fault"],
    )
    others = (
        s.http.get("/datasets").json(),
        s.http.get("/jobs").json()["total"],
        s.http.get("/calibrations").json(),
    )
    exports = (
        sorted(p.name for p in (s.studio.data_dir / "exports").glob("*"))
        if (s.studio.data_dir / "exports").exists()
        else []
    )
    return episodes, rig, str(others), exports, sorted(p.name for p in s.studio.data_dir.iterdir())


def test_garbage_to_every_route_is_4xx_and_changes_nothing(s: Served) -> None:
    routes = _routes(s)
    assert len(routes) >= 30  # every resource is documented
    before = _fingerprint(s)
    failures = []
    for method, path, op in routes:
        has_params = "{" in path
        cases = [  # mixed garbage everywhere (no valid client id: a bare route is then valid)
            (BAD_PATH_VALUES[i % 6], BAD_BODIES[i], BAD_QUERIES[i % 3], HEADERS[1 + i % 2])
            for i in range(len(BAD_BODIES))
        ]
        if "requestBody" in op:  # ... and garbage bodies that get past path and headers
            cases += [("1", body, {}, HEADERS[0]) for body in BAD_BODIES]
        for value, body, query, headers in cases:
            url = _fill(path, value) if has_params else path
            r = s.http.request(
                method,
                url,
                content=body,
                params=query,
                headers={**headers, "content-type": "application/json"},
            )
            takes_input = has_params or "requestBody" in op or _needs_client(op)
            if r.status_code >= 500 or (takes_input and not 400 <= r.status_code < 500):
                failures.append(f"{method} {url} {body[:40]!r} {query} -> {r.status_code}")
            elif r.status_code >= 400 and "json" in r.headers.get("content-type", ""):
                assert r.json().get("detail"), f"{method} {url}: no message"
    assert not failures, "\n".join(failures[:20])
    assert _fingerprint(s) == before


@pytest.mark.parametrize(
    ("method", "path", "kwargs"),
    [
        ("POST", "/episodes/1/export", {"json": {"name": "../../outside"}}),
        ("POST", "/episodes/1/export", {"json": {"name": "/etc/passwd"}}),
        ("POST", "/episodes/1/export", {"json": {"name": ".."}}),
        ("GET", "/episodes/1/frames/0/..%2F..%2Fstudio.db", {}),
        ("GET", "/calibrations/1/plots/..%2F..%2Fstudio.db", {}),
        ("GET", "/datasets/..%2F..%2Fstudio.db", {}),
        ("POST", "/datasets", {"json": {"name": "../up", "episode_ids": [1]}}),
        ("GET", "/rig/images/..%2Fstudio.db", {}),
    ],
)
def test_traversal_attempts_are_refused(s: Served, method: str, path: str, kwargs: dict) -> None:
    before = sorted(
        p.relative_to(s.studio.data_dir.parent) for p in s.studio.data_dir.parent.rglob("*")
    )
    r = s.http.request(method, path, **kwargs)
    assert 400 <= r.status_code < 500, r.text
    assert r.json()["detail"]
    after = sorted(
        p.relative_to(s.studio.data_dir.parent) for p in s.studio.data_dir.parent.rglob("*")
    )
    assert [p for p in after if not str(p).endswith(("-wal", "-shm"))] == [
        p for p in before if not str(p).endswith(("-wal", "-shm"))
    ]
