"""Operator inputs to a running program: the Mode switch, Finish and the verdict.

A program that takes an input says so at its start (``ctx.operator.accept("mode_switch",
...)``); the operator's input then arrives as a rig command (``mode_switch``, ``finish``,
``verdict``), from the lease holder only, whether it comes from a browser button, a
hotkey or ``POST /rig/...``: every client goes through the same queue, the same lease
check and the same record of when the input arrived. An input the running program does
not take is refused (409) with what it does take, so nothing is silently dropped.

- ``mode_switch``: a replay with operator labels switches the STS to tactile at the
  first step that begins after the press arrived; :attr:`OperatorInputs.switch` keeps
  the press (who, when it arrived) and the step it landed on.
- ``finish``: end a teach now and keep the demo (cancelling a program aborts its
  episode instead).
- ``verdict``: success or failure from the operator. On hardware it is the episode's
  outcome; on the twin the automatic check decides unless the operator gave one, and
  the override is recorded with the check's own outcome beside it.

The hand target of a teach on the twin is the ``hand_target`` command (it goes to the
robot directly, program or not). Thread-safe: commands set, the rig thread reads.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass, field
from datetime import UTC, datetime

from backend.rig.errors import InputNotTaken

INPUTS = ("mode_switch", "finish", "verdict")
VERDICTS = ("success", "failure")


@dataclass
class Press:
    """One Mode switch press: who, when it reached the rig, and where it landed."""

    client: str | None
    arrived: float  # time.monotonic() when the command ran in the rig thread
    arrived_wall: float  # time.time() at the same moment
    step: int | None = None  # the step it landed on (None until the program took it)
    landed: float | None = None  # time.monotonic() when the program took it

    @property
    def latency_ms(self) -> float | None:
        """Press arrived -> the step it landed on began, ms."""
        return None if self.landed is None else 1e3 * (self.landed - self.arrived)

    def to_dict(self) -> dict:
        return {
            "client": self.client,
            "arrived": datetime.fromtimestamp(self.arrived_wall, UTC).isoformat(),
            "step": self.step,
            "latency_ms": self.latency_ms,
        }


@dataclass(frozen=True)
class Verdict:
    outcome: str
    reason: str | None
    client: str | None
    at: str = field(default_factory=lambda: datetime.now(UTC).isoformat(timespec="seconds"))

    def to_dict(self) -> dict:
        return {"outcome": self.outcome, "reason": self.reason, "by": self.client, "at": self.at}

    def note(self, automatic: str | None) -> str:
        """The line recorded in the episode's notes."""
        auto = f"; the automatic check said {automatic}" if automatic else ""
        why = f" ({self.reason})" if self.reason else ""
        return f"operator verdict: {self.outcome}{why} by {self.client} at {self.at}{auto}"


class OperatorInputs:
    """The operator inputs of one program run (see the module docstring)."""

    def __init__(self, program: str = "program") -> None:
        self._program = program
        self._lock = threading.Lock()
        self._accepts: frozenset[str] = frozenset()
        self._pending: Press | None = None
        self.switch: Press | None = None  # the press that landed
        self._finish = False
        self.verdict: Verdict | None = None

    # ------------------------------------------------------------ the program's side
    def accept(self, *inputs: str) -> None:
        """Declare the inputs this program takes (rig thread, at the program's start)."""
        unknown = [i for i in inputs if i not in INPUTS]
        if unknown:
            raise ValueError(f"unknown operator inputs {unknown}; valid: {', '.join(INPUTS)}")
        with self._lock:
            self._accepts = self._accepts | frozenset(inputs)

    @property
    def accepts(self) -> frozenset[str]:
        return self._accepts

    def take_switch(self, step: int) -> Press | None:
        """The pending press, landed on ``step`` (None when there is none)."""
        with self._lock:
            press, self._pending = self._pending, None
            if press is not None:
                press.step, press.landed = step, time.monotonic()
                self.switch = press
            return press

    def finish_requested(self) -> bool:
        return self._finish

    # ------------------------------------------------------------ the commands' side
    def require(self, name: str, what: str) -> None:
        """InputNotTaken (409) unless this run takes input ``name``."""
        if name not in self._accepts:
            takes = ", ".join(sorted(self._accepts)) or "no operator input"
            raise InputNotTaken(
                f"the running program ({self._program}) takes no {what}; it takes {takes}"
            )

    def press_switch(self, client: str | None) -> Press:
        with self._lock:
            self.require("mode_switch", "Mode switch")
            if self.switch is not None:
                raise InputNotTaken(
                    f"the mode already switched at step {self.switch.step}; "
                    "correct it in Review after the replay"
                )
            if self._pending is None:
                self._pending = Press(client, time.monotonic(), time.time())
            return self._pending

    def request_finish(self, client: str | None) -> None:
        with self._lock:
            self.require("finish", "Finish")
            self._finish = True

    def give_verdict(self, client: str | None, outcome: str, reason: str | None = None) -> Verdict:
        if outcome not in VERDICTS:
            raise ValueError(f"verdict must be one of {', '.join(VERDICTS)}, got {outcome!r}")
        if reason is not None and len(reason) > 500:
            raise ValueError("the verdict's reason is at most 500 characters")
        with self._lock:
            self.require("verdict", "verdict")
            self.verdict = Verdict(outcome, reason or None, client)
            return self.verdict


def with_verdict(
    verdict: Verdict | None, outcome: str, reason: str | None
) -> tuple[str, str | None, str | None]:
    """(outcome, failure reason, notes) of an episode the automatic check judged
    ``outcome`` ("unknown" without one, as on hardware) and the operator perhaps gave
    ``verdict``: the operator's verdict wins, and the notes record it with the check's
    own outcome when there was one. Without a verdict: as judged, no notes."""
    if verdict is None:
        return outcome, reason, None
    automatic = outcome if outcome != "unknown" else None
    why = verdict.reason if verdict.outcome == "failure" else None
    return verdict.outcome, why, verdict.note(automatic)
