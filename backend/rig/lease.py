"""The control lease: which client may command motion, with a deadman timeout.

A client acquires the lease with its id and renews it by heartbeat (any renew or
motion command counts); without one for ``ttl_s`` seconds the lease expires. Every
change of holder (acquire, release, expiry) bumps :attr:`Lease.epoch` and is queued
as an event that the rig thread takes each control period: losing the holder stops
motion (the arm holds its pose, freedrive off), cancels the running program and aborts
the episode being recorded. Observe-only clients never need the lease.

Thread-safe: HTTP handlers and UI callbacks call it directly; the clock is injectable
for tests (seconds, monotonic).
"""

from __future__ import annotations

import re
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

_CLIENT_ID = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.:@\-]{0,63}$")


class LeaseError(RuntimeError):
    """A lease operation or a motion command was refused; the message says who holds it."""

    def __init__(self, message: str, holder: str | None) -> None:
        super().__init__(message)
        self.holder = holder


class LeaseHeld(LeaseError):
    """Another client holds the lease (HTTP 423)."""


class LeaseRequired(LeaseError):
    """The caller does not hold the lease and nobody else does either (HTTP 409)."""


@dataclass(frozen=True)
class LeaseInfo:
    holder: str | None
    expires_in_s: float | None
    ttl_s: float
    epoch: int

    def to_dict(self) -> dict[str, object]:
        return {
            "holder": self.holder,
            "expires_in_s": self.expires_in_s,
            "ttl_s": self.ttl_s,
            "epoch": self.epoch,
        }


@dataclass(frozen=True)
class LeaseEvent:
    kind: str  # "acquired", "released", "expired"
    client_id: str
    epoch: int


def check_client_id(client_id: object) -> str:
    if not isinstance(client_id, str) or not _CLIENT_ID.match(client_id):
        raise ValueError(
            f"client id {client_id!r} is not valid: 1-64 characters of letters, digits and "
            "_ . : @ -, starting with a letter or digit"
        )
    return client_id


class Lease:
    """See the module docstring. ``ttl_s``: seconds without a heartbeat before expiry."""

    def __init__(self, ttl_s: float = 3.0, clock: Callable[[], float] = time.monotonic) -> None:
        if not ttl_s > 0:
            raise ValueError(f"lease ttl must be > 0 s, got {ttl_s}")
        self.ttl_s = float(ttl_s)
        self._clock = clock
        self._lock = threading.Lock()
        self._holder: str | None = None
        self._deadline = 0.0
        self.epoch = 0
        self._events: list[LeaseEvent] = []

    def _expire(self, now: float) -> None:
        if self._holder is not None and now >= self._deadline:
            self._change("expired", self._holder, None)

    def _change(self, kind: str, client_id: str, new_holder: str | None) -> None:
        self.epoch += 1
        self._holder = new_holder
        self._events.append(LeaseEvent(kind, client_id, self.epoch))

    def acquire(self, client_id: str) -> LeaseInfo:
        """Take the free lease (or renew one already held); LeaseHeld names the holder."""
        check_client_id(client_id)
        with self._lock:
            now = self._clock()
            self._expire(now)
            if self._holder not in (None, client_id):
                raise self._held_error(now, "acquire")
            if self._holder is None:
                self._change("acquired", client_id, client_id)
            self._deadline = now + self.ttl_s
            return self._info(now)

    def renew(self, client_id: str) -> LeaseInfo:
        """Heartbeat: extend the holder's lease by ttl_s."""
        with self._lock:
            now = self._clock()
            self._require(client_id, now, "renew")
            self._deadline = now + self.ttl_s
            return self._info(now)

    def release(self, client_id: str) -> LeaseInfo:
        with self._lock:
            now = self._clock()
            self._require(client_id, now, "release")
            self._change("released", client_id, None)
            return self._info(now)

    def require(self, client_id: str | None, action: str = "command motion") -> int:
        """Raise unless ``client_id`` holds the lease; counts as a heartbeat. Returns the epoch."""
        with self._lock:
            now = self._clock()
            self._require(client_id, now, action)
            self._deadline = now + self.ttl_s
            return self.epoch

    def _require(self, client_id: str | None, now: float, action: str) -> None:
        self._expire(now)
        if self._holder is not None and self._holder == client_id:
            return
        if self._holder is None:
            raise LeaseRequired(
                f"client {client_id!r} may not {action}: nobody holds the control lease; "
                "acquire it first (POST /rig/lease)",
                None,
            )
        raise self._held_error(now, action, client_id)

    def _held_error(self, now: float, action: str, client_id: str | None = None) -> LeaseHeld:
        left = max(0.0, self._deadline - now)
        who = f"client {client_id!r}" if client_id else "this client"
        return LeaseHeld(
            f"{who} may not {action}: the control lease is held by {self._holder!r} "
            f"(expires in {left:.1f} s without a heartbeat)",
            self._holder,
        )

    def extend(self, client_id: str | None) -> None:
        """Restart the holder's ttl after a long command (time the rig spent on the holder's
        command does not count against its heartbeat); no effect for anyone else."""
        with self._lock:
            if client_id is not None and self._holder == client_id:
                self._deadline = self._clock() + self.ttl_s

    def holds(self, client_id: str | None) -> bool:
        with self._lock:
            self._expire(self._clock())
            return client_id is not None and self._holder == client_id

    def info(self) -> LeaseInfo:
        with self._lock:
            now = self._clock()
            self._expire(now)
            return self._info(now)

    def _info(self, now: float) -> LeaseInfo:
        left = None if self._holder is None else round(max(0.0, self._deadline - now), 3)
        return LeaseInfo(self._holder, left, self.ttl_s, self.epoch)

    def take_events(self) -> list[LeaseEvent]:
        """Changes of holder since the last call (expiring a stale lease first)."""
        with self._lock:
            self._expire(self._clock())
            events, self._events = self._events, []
            return events
