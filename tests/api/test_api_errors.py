"""The error table: every rig error gets a deliberate status, a new one falls back to its
base's, and the body says which error it was (through the ASGI stack of a minimal app)."""

from __future__ import annotations

import asyncio
import inspect

import httpx
import pytest
from fastapi import FastAPI

from backend.api.errors import install_error_handlers, status_for
from backend.rig import errors

RIG_ERRORS = [
    cls
    for _, cls in inspect.getmembers(errors, inspect.isclass)
    if issubclass(cls, errors.RigError)
]


@pytest.mark.parametrize("cls", RIG_ERRORS, ids=lambda c: c.__name__)
def test_every_rig_error_maps_to_a_status_that_is_not_a_bug(cls):
    status = status_for(cls)
    assert status is not None and 400 <= status < 600 and status != 500


def test_a_new_rig_error_falls_back_to_its_base_class():
    class Unforeseen(errors.RigError):
        pass

    class AnotherHolder(errors.LeaseHeld):
        pass

    assert status_for(Unforeseen) == status_for(errors.RigError) == 409
    assert status_for(AnotherHolder) == status_for(errors.LeaseHeld) == 423
    assert status_for(errors.SafetyError) == 422
    assert status_for(errors.RigNotRunning) == 503
    assert status_for(KeyError) is None  # not a domain error: stays a 500


def test_the_store_states_map_to_their_own_statuses():
    from backend import store as st

    assert status_for(st.StoreFull) == 507  # insufficient storage
    assert status_for(st.EpisodePurged) == 410  # gone
    assert status_for(st.DatasetNotFound) == 404
    assert status_for(st.StoreBusy) == 503


def test_an_unlisted_rig_error_is_answered_with_its_base_status_and_name():
    class Unforeseen(errors.RigError):
        pass

    app = FastAPI()
    install_error_handlers(app)

    @app.get("/held")
    def held() -> None:
        raise errors.LeaseHeld("the lease is held by 'alice'", holder="alice")

    @app.get("/unforeseen")
    def unforeseen() -> None:
        raise Unforeseen("the rig said no")

    async def ask(path: str) -> httpx.Response:
        transport = httpx.ASGITransport(app=app)
        async with httpx.AsyncClient(transport=transport, base_url="http://studio") as client:
            return await client.get(path)

    r = asyncio.run(ask("/held"))
    assert r.status_code == 423
    assert r.json() == {
        "detail": "the lease is held by 'alice'",
        "error": "LeaseHeld",
        "holder": "alice",
    }
    r = asyncio.run(ask("/unforeseen"))
    assert r.status_code == 409
    assert r.json() == {"detail": "the rig said no", "error": "Unforeseen"}
