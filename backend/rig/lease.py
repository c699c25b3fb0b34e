"""The control lease: which client may command motion, with a deadman timeout.

Control is a secret, not a name. :meth:`Lease.acquire` takes a client id (a label for
display and logs: ``ui-3``, ``eval-job-7``) and returns a :class:`LeaseGrant` whose
``token`` is a random, unguessable string; every later renew, release and motion
command must present that token. Knowing the holder's client id (which every browser
is shown) gives nothing. A heartbeat (renew or any motion command) is needed within
``ttl_s`` seconds or the lease expires. Every change of holder (acquire, release,
revoke, expiry) bumps :attr:`Lease.epoch` and is queued as an event that the rig
thread takes each control period: losing the holder stops motion (the arm holds its
pose, freedrive off), cancels the running program and aborts the episode being
recorded. Observe-only clients never need the lease. Refusals are logged (WARNING).

Thread-safe: HTTP handlers and UI callbacks call it directly; the clock is injectable
for tests (seconds, monotonic).
"""

from __future__ import annotations

import hmac
import logging
import re
import secrets
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

from backend.rig.errors import LeaseError, LeaseHeld, LeaseRequired

log = logging.getLogger(__name__)

_CLIENT_ID = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.:@\-]{0,63}$")


@dataclass(frozen=True)
class LeaseInfo:
    """What anyone may see about the lease (never the token)."""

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
class LeaseGrant:
    """What the acquirer alone gets: the token to present, and the lease's state."""

    token: str
    info: LeaseInfo

    @property
    def holder(self) -> str | None:
        return self.info.holder

    def to_dict(self) -> dict[str, object]:
        return {**self.info.to_dict(), "token": self.token}


@dataclass(frozen=True)
class LeaseEvent:
    kind: str  # "acquired", "released", "expired", "revoked"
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
        self._token: str | None = None
        self._deadline = 0.0
        self.epoch = 0
        self._events: list[LeaseEvent] = []

    def _expire(self, now: float) -> None:
        if self._holder is not None and now >= self._deadline:
            self._change("expired", self._holder, None)

    def _change(self, kind: str, client_id: str, new_holder: str | None) -> None:
        self.epoch += 1
        self._holder = new_holder
        self._token = secrets.token_urlsafe(24) if new_holder is not None else None
        self._events.append(LeaseEvent(kind, client_id, self.epoch))

    def _is_holder(self, token: str | None) -> bool:
        return (
            self._token is not None
            and isinstance(token, str)
            and hmac.compare_digest(token.encode(), self._token.encode())
        )

    def acquire(self, client_id: str, token: str | None = None) -> LeaseGrant:
        """Take the free lease as ``client_id`` and get a fresh token; with the current
        token, renew it instead (same token). LeaseHeld names the holder otherwise, even
        when ``client_id`` is the holder's: the id is a label, not a credential."""
        check_client_id(client_id)
        with self._lock:
            now = self._clock()
            self._expire(now)
            if self._holder is not None and not self._is_holder(token):
                raise self._held_error(now, "acquire the lease", client_id)
            if self._holder is None:
                self._change("acquired", client_id, client_id)
            self._deadline = now + self.ttl_s
            assert self._token is not None
            return LeaseGrant(self._token, self._info(now))

    def renew(self, token: str | None) -> LeaseInfo:
        """Heartbeat: extend the holder's lease by ttl_s."""
        with self._lock:
            now = self._clock()
            self._require(token, now, "renew the lease")
            self._deadline = now + self.ttl_s
            return self._info(now)

    def release(self, token: str | None) -> LeaseInfo:
        with self._lock:
            now = self._clock()
            self._require(token, now, "release the lease")
            assert self._holder is not None
            self._change("released", self._holder, None)
            return self._info(now)

    def revoke(self, reason: str) -> LeaseInfo:
        """Take the lease from whoever holds it (in-process only: shutdown, tests); the rig
        stops motion as on expiry. No effect when nobody holds it."""
        with self._lock:
            now = self._clock()
            self._expire(now)
            if self._holder is not None:
                log.warning("control lease of %r revoked: %s", self._holder, reason)
                self._change("revoked", self._holder, None)
            return self._info(now)

    def require(self, token: str | None, action: str = "command motion", caller: str = "") -> str:
        """Raise unless ``token`` is the holder's; counts as a heartbeat. Returns the
        holder's client id (the label to record as the actor). ``caller``: who asked,
        as they said (for the refusal's log line only)."""
        with self._lock:
            now = self._clock()
            self._require(token, now, action, caller)
            self._deadline = now + self.ttl_s
            assert self._holder is not None
            return self._holder

    def _require(self, token: str | None, now: float, action: str, caller: str = "") -> None:
        self._expire(now)
        if self._holder is not None and self._is_holder(token):
            return
        if self._holder is None:
            err: LeaseError = LeaseRequired(
                f"{_who(caller)} may not {action}: nobody holds the control lease; "
                "acquire it first (POST /rig/lease) and present its token",
                None,
            )
        else:
            err = self._held_error(now, action, caller, with_token=token is not None)
        log.warning("lease refusal: %s", err)
        raise err

    def _held_error(
        self, now: float, action: str, caller: str | None = None, *, with_token: bool = False
    ) -> LeaseHeld:
        left = max(0.0, self._deadline - now)
        why = "its lease token is not the holder's" if with_token else "it presented no lease token"
        return LeaseHeld(
            f"{_who(caller)} may not {action}: the control lease is held by {self._holder!r} "
            f"(expires in {left:.1f} s without a heartbeat) and {why}",
            self._holder,
        )

    def extend(self, token: str | None) -> None:
        """Restart the holder's ttl after a long command (time the rig spent on the holder's
        command does not count against its heartbeat); no effect for anyone else."""
        with self._lock:
            if self._holder is not None and self._is_holder(token):
                self._deadline = self._clock() + self.ttl_s

    def holds(self, token: str | None) -> bool:
        """Whether ``token`` is the current holder's (unexpired) token."""
        with self._lock:
            self._expire(self._clock())
            return self._holder is not None and self._is_holder(token)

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


def _who(caller: str | None) -> str:
    return f"client {caller!r}" if caller else "this client"
