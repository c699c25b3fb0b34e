"""Off loopback the API needs an access token: it refuses to start without one, and
refuses requests and WebSockets that do not carry it."""

from __future__ import annotations

from collections.abc import Iterator

import httpx
import pytest
from api_helpers import Served, served
from websockets.exceptions import InvalidStatus
from websockets.sync.client import connect

from backend.api.settings import ApiSettings, InsecureBind, is_loopback

TOKEN = "correct-horse-battery"


def test_binding_off_loopback_without_a_token_is_refused() -> None:
    with pytest.raises(InsecureBind, match="access token"):
        ApiSettings(host="0.0.0.0")
    with pytest.raises(InsecureBind):
        ApiSettings(host="192.168.1.20", token="")
    assert is_loopback("127.0.0.1") and is_loopback("::1") and is_loopback("localhost")
    assert not is_loopback("0.0.0.0") and not is_loopback("example.org")


@pytest.fixture(scope="module")
def s(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Served]:
    api = ApiSettings(host="0.0.0.0", port=0, token=TOKEN)
    with served(tmp_path_factory.mktemp("token"), api=api, token=TOKEN) as srv:
        yield srv


def test_requests_without_the_token_are_refused(s: Served) -> None:
    assert s.http.get("/health").status_code == 200  # the fixture's client sends it
    bare = httpx.get(s.url + "/episodes")
    assert bare.status_code == 401 and "access token" in bare.json()["detail"]
    wrong = httpx.get(s.url + "/episodes", headers={"Authorization": "Bearer nope-nope-nope"})
    assert wrong.status_code == 401
    motion = httpx.post(s.url + "/rig/lease", headers={"X-Client-Id": "mallory"})
    assert motion.status_code == 401
    assert s.studio.rig.lease.info().holder is None
    assert httpx.get(s.url + "/openapi.json").status_code == 401


def test_websocket_takes_the_token_as_a_query_parameter(s: Served) -> None:
    ws_url = s.url.replace("http://", "ws://") + "/rig/stream?images=none"
    with pytest.raises(InvalidStatus), connect(ws_url) as ws:
        ws.recv(timeout=5)
    with connect(f"{ws_url}&token={TOKEN}") as ws:
        assert "seq" in ws.recv(timeout=5)
