"""The control lease on a fake clock: acquire, heartbeat, expiry, and the events the rig
thread acts on."""

from __future__ import annotations

import pytest

from backend.rig.lease import Lease, LeaseHeld, LeaseRequired


class Clock:
    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


def test_expiry_without_heartbeat_releases_and_reports() -> None:
    clock = Clock()
    lease = Lease(ttl_s=2.0, clock=clock)
    lease.acquire("a")
    clock.t += 1.5
    lease.renew("a")
    clock.t += 1.5
    assert lease.holds("a")  # renewed 1.5 s ago
    clock.t += 0.6
    assert not lease.holds("a")
    assert [(e.kind, e.client_id) for e in lease.take_events()] == [
        ("acquired", "a"),
        ("expired", "a"),
    ]
    with pytest.raises(LeaseRequired, match="acquire it first"):
        lease.renew("a")
    lease.acquire("b")
    assert lease.info().holder == "b"


def test_holder_is_named_and_ids_are_checked() -> None:
    lease = Lease(ttl_s=3.0, clock=Clock())
    lease.acquire("ui-1")
    with pytest.raises(LeaseHeld, match="'ui-1'") as err:
        lease.require("script", "send an action")
    assert err.value.holder == "ui-1"
    with pytest.raises(LeaseHeld):
        lease.release("script")
    with pytest.raises(ValueError, match="client id"):
        lease.acquire("../etc")
    assert lease.acquire("ui-1").holder == "ui-1"  # acquiring again renews
    epoch = lease.epoch
    lease.release("ui-1")
    assert lease.epoch == epoch + 1 and lease.info().holder is None


def test_extend_forgives_time_spent_on_the_holders_command() -> None:
    clock = Clock()
    lease = Lease(ttl_s=1.0, clock=clock)
    lease.acquire("a")
    clock.t += 0.9  # a slow reset ran meanwhile
    lease.extend("a")
    clock.t += 0.9
    assert lease.holds("a")
    lease.extend("b")  # nobody else's
    assert lease.info().holder == "a"
