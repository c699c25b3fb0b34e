"""The control lease on a fake clock: a secret token issued at acquire, heartbeat,
expiry, and the events the rig thread acts on."""

from __future__ import annotations

import logging

import pytest

from backend.rig.errors import LeaseHeld, LeaseRequired
from backend.rig.lease import Lease


class Clock:
    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


def test_expiry_without_heartbeat_releases_and_reports() -> None:
    clock = Clock()
    lease = Lease(ttl_s=2.0, clock=clock)
    a = lease.acquire("a").token
    clock.t += 1.5
    lease.renew(a)
    clock.t += 1.5
    assert lease.holds(a)  # renewed 1.5 s ago
    clock.t += 0.6
    assert not lease.holds(a)
    assert [(e.kind, e.client_id) for e in lease.take_events()] == [
        ("acquired", "a"),
        ("expired", "a"),
    ]
    with pytest.raises(LeaseRequired, match="acquire it first"):
        lease.renew(a)
    lease.acquire("b")
    assert lease.info().holder == "b"


def test_the_holders_id_is_a_label_not_a_credential(caplog) -> None:
    lease = Lease(ttl_s=3.0, clock=Clock())
    grant = lease.acquire("ui-1")
    assert len(grant.token) >= 32 and grant.token not in str(lease.info().to_dict())
    caplog.set_level(logging.WARNING, logger="backend.rig.lease")
    for copier in ("ui-1", "script"):  # the holder's id, shown to every browser, or another
        with pytest.raises(LeaseHeld, match="held by 'ui-1'") as err:
            lease.acquire(copier)
        assert err.value.holder == "ui-1"
    for wrong in (None, "ui-1", grant.token[:-1] + "x"):
        with pytest.raises(LeaseHeld, match="'ui-1'"):
            lease.require(wrong, "send an action", "ui-1")
        with pytest.raises(LeaseHeld):
            lease.release(wrong)
        assert not lease.holds(wrong)
    assert "send an action" in caplog.text  # refusals are logged
    assert lease.require(grant.token, "send an action") == "ui-1"  # the actor's label
    assert lease.acquire("ui-1", grant.token).token == grant.token  # the holder renews
    with pytest.raises(ValueError, match="client id"):
        lease.acquire("../etc")
    epoch = lease.epoch
    lease.release(grant.token)
    assert lease.epoch == epoch + 1 and lease.info().holder is None
    again = lease.acquire("ui-1")
    assert again.token != grant.token and not lease.holds(grant.token)  # a fresh secret


def test_extend_forgives_time_spent_on_the_holders_command() -> None:
    clock = Clock()
    lease = Lease(ttl_s=1.0, clock=clock)
    a = lease.acquire("a").token
    clock.t += 0.9  # a slow reset ran meanwhile
    lease.extend(a)
    clock.t += 0.9
    assert lease.holds(a)
    lease.extend("a")  # the id is no token: no effect
    clock.t += 0.2
    assert lease.info().holder is None


def test_revoke_takes_the_lease_and_stops_motion() -> None:
    lease = Lease(ttl_s=3.0, clock=Clock())
    a = lease.acquire("a").token
    lease.take_events()
    lease.revoke("the test ended")
    assert not lease.holds(a) and lease.info().holder is None
    assert [e.kind for e in lease.take_events()] == ["revoked"]
