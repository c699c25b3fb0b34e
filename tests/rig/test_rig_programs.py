"""Programs run step by step in the rig thread and record through the recorder hook."""

from __future__ import annotations

import threading

import pytest

from backend import store as st
from backend.rig.errors import ProgramBusy, ProgramCancelled
from backend.rig.rig import Rig


def press(robot, ctx, steps: int, fail_at: int | None = None):
    ctx.begin_episode(kind="raw", task="FlatHandleOpen", notes="scripted")
    for i in range(steps):
        if i == fail_at:
            raise RuntimeError("lost the handle")
        robot.apply_action([0.0, 0.0, 0.004, 0.0, 0.0, 0.0])
        ctx.set_step(mode_label="tactile", truth={"phase": i})
        ctx.report(i / steps, f"step {i}")
        yield
    ep = ctx.finish_episode(outcome="success")
    return ep.id


def test_program_records_one_step_per_period(fake_rig: Rig, store: st.Store) -> None:
    op = fake_rig.lease.acquire("op").token
    handle = fake_rig.run_program(press, 6, token=op, name="press")
    episode_id = handle.wait(10)
    assert handle.status == "succeeded" and handle.progress == 1.0
    ep = st.get_episode(store, episode_id=episode_id)
    assert ep.status == "complete" and ep.step_count == 6 and ep.start_joints is not None
    steps = st.get_steps(store, episode_id=episode_id, images=True)
    assert [s.action[2] for s in steps] == [0.004] * 6
    assert [s.ground_truth["phase"] for s in steps] == list(range(6))
    assert all(s.mode_label == "tactile" and s.wrench is not None for s in steps)
    assert steps[0].images["sts"].shape == (120, 212, 3)
    assert [round(s.t, 6) for s in steps] == [round(0.1 * i, 6) for i in range(6)]


def test_failing_program_aborts_its_episode(fake_rig: Rig, store: st.Store) -> None:
    op = fake_rig.lease.acquire("op").token
    handle = fake_rig.run_program(press, 10, fail_at=3, token=op)
    with pytest.raises(RuntimeError, match="lost the handle"):
        handle.wait(10)
    ep = st.list_episodes(store).items[0]
    assert ep.status == "aborted" and "lost the handle" in ep.abort_reason


def test_cancel_runs_finally_and_aborts(fake_rig: Rig, store: st.Store) -> None:
    cleaned = threading.Event()

    def forever(robot, ctx):
        ctx.begin_episode(kind="raw", task="GlassKnobOpen")
        try:
            while True:
                yield
        finally:
            cleaned.set()

    op = fake_rig.lease.acquire("op").token
    handle = fake_rig.run_program(forever, token=op)
    fake_rig.wait_ticks(3)
    with pytest.raises(ProgramBusy):
        fake_rig.run_program(forever, token=op)
    with pytest.raises(ProgramBusy):
        fake_rig.apply_action([0.0] * 6, token=op)  # the program owns the arm
    fake_rig.set_sts_mode("visual", token=op)  # the operator may still switch modes
    handle.cancel("operator pressed stop")
    with pytest.raises(ProgramCancelled, match="operator pressed stop"):
        handle.wait(5)
    assert cleaned.is_set()
    ep = st.list_episodes(store).items[0]
    assert ep.status == "aborted" and "operator pressed stop" in ep.abort_reason


def test_losing_the_lease_cancels_the_program(fake_rig: Rig) -> None:
    def idle(robot, ctx):
        while True:
            yield

    op = fake_rig.lease.acquire("op").token
    handle = fake_rig.run_program(idle, token=op)
    fake_rig.lease.release(op)
    with pytest.raises(ProgramCancelled, match="lease"):
        handle.wait(5)


def test_step_hook_sees_every_snapshot(fake_rig: Rig) -> None:
    seen: list[int] = []
    remove = fake_rig.add_step_hook(lambda snap: seen.append(snap.seq))
    fake_rig.wait_ticks(5)
    remove()
    assert len(seen) >= 4 and seen == sorted(seen)
