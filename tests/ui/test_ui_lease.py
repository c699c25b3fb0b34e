"""Two browsers: one holds the control lease, the other watches and is refused."""

from __future__ import annotations

import dataclasses
import re

import numpy as np
import pytest
from ui_helpers import (
    choose,
    click,
    drag_hand_handle,
    fill,
    shot,
    tab,
    viser_client,
    wait_text,
    wait_until,
)

from backend import store as st
from sim.tasks import TASKS

pytestmark = pytest.mark.browser


def test_second_browser_cannot_command_motion(open_page, ui_studio):
    studio = ui_studio[0]
    first, second = open_page(), open_page()
    click(first, "Take control")
    wait_text(first, "You hold control")
    holder = wait_until(lambda: studio.rig.lease.info().holder, 10, "a lease holder")
    wait_text(second, f"control is held by {holder}")

    before = studio.rig.latest.task
    tab(second, "Teach")
    click(second, "Reset task")
    wait_text(second, "does not hold the control lease", timeout=10)
    click(second, "Take control")
    wait_text(second, "held by", timeout=10)
    shot(second, "lease-refused")
    assert studio.rig.lease.info().holder == holder
    second.wait_for_timeout(500)
    assert studio.rig.latest.task == before  # nothing moved

    tab(first, "Teach")
    click(first, "Reset task")
    wait_until(lambda: studio.rig.latest.task == "FlatHandleOpen", 15, "the first browser's reset")


def test_a_watchers_drag_moves_nothing_while_the_holder_records(open_page, ui_studio):
    """Two browsers, each with its own hand handle. The holder teaches by dragging its
    handle; the watcher drags its own 18 cm meanwhile: it is told the drag was refused,
    its handle goes back to the tool, the holder's handle and the arm do not move, and
    the recorded demo shows no jump."""
    studio, service = ui_studio
    rig, store = studio.rig, studio.store
    holder_page, holder = viser_client(service.app, open_page)
    watcher_page, watcher = viser_client(service.app, open_page)
    click(holder_page, "Take control")
    wait_text(holder_page, "You hold control")
    tab(holder_page, "Teach")
    speed = rig.config.speed  # quarter real time: the demo outlasts a slow machine's clicks
    rig.config = dataclasses.replace(rig.config, speed=0.25)
    try:
        _teach_while_watched(rig, store, holder_page, holder, watcher_page, watcher)
    finally:
        rig.config = dataclasses.replace(rig.config, speed=speed)


def _teach_while_watched(rig, store, holder_page, holder, watcher_page, watcher) -> None:
    tab(watcher_page, "Teach")
    resets = rig.latest.resets
    click(holder_page, "Reset task")
    wait_until(lambda: rig.latest.resets > resets and rig.program is None, 30, "the reset")
    click(holder_page, "Record")
    wait_until(lambda: rig.program is not None, 60, "the teach program")
    # the holder pulls the tool with its handle; the recording starts once it moved 5 mm
    drag_hand_handle(holder_page, holder, -0.06)
    wait_until(lambda: rig.latest.recording is not None, 120, "the recording to start")
    held = holder.hand.handle.position.copy()
    tool = rig.latest.tool_pos.copy()

    drag_hand_handle(watcher_page, watcher, 0.18)  # what moved the arm 18 cm before
    wait_text(watcher_page, "Drag refused", timeout=30)
    shot(watcher_page, "lease-drag-refused")
    watcher_page.wait_for_timeout(1500)
    assert watcher.hand.refused >= 1
    # the holder's handle and the arm may still settle from the holder's own 6 cm drag
    # (its last updates arrive late on a loaded machine), but nothing goes 18 cm
    assert np.linalg.norm(holder.hand.handle.position - held) < 0.07
    assert np.linalg.norm(rig.latest.tool_pos - tool) < 0.07
    assert np.linalg.norm(watcher.hand.handle.position - rig.latest.tool_pos) < 0.01

    if rig.program is not None:
        click(holder_page, "Stop")
    holder_page.get_by_text(re.compile(r"Raw demo \d+")).filter(visible=True).first.wait_for(
        timeout=60_000
    )
    raw = st.list_episodes(store, kind="raw", limit=1).items[0]
    poses = np.array([s.measured_pose[:3] for s in st.get_steps(store, episode_id=raw.id)])
    assert len(poses) >= 5
    assert np.linalg.norm(np.diff(poses, axis=0), axis=1).max() < 0.02  # no jump
    assert np.linalg.norm(poses - poses[0], axis=1).max() < 0.1  # no 18 cm excursion


def test_a_reset_to_another_task_moves_handle_doors_and_live_task(open_page, ui_studio):
    """After a reset (here to a task whose door starts open, then to one on the other
    door), every browser's handle sits on the tool, the 3-D doors are the twin's, and
    the Live panel names the new task and seed."""
    studio, service = ui_studio
    rig, arm = studio.rig, service.app.arm
    page, holder = viser_client(service.app, open_page)
    watcher_page, watcher = viser_client(service.app, open_page)
    click(page, "Take control")
    wait_text(page, "You hold control")
    tab(page, "Teach")
    for task, seed in (("GlassKnobClose", 2), ("FlatHandleOpen", 5)):
        choose(page, "Task", task)
        fill(page, "Seed", str(seed))
        resets = rig.latest.resets
        click(page, "Reset task")
        wait_until(lambda r=resets: rig.latest.resets > r, 30, f"the reset to {task}")
        for p in (page, watcher_page):
            wait_text(p, f"{task} (seed {seed})", timeout=30)
        for session in (holder, watcher):
            wait_until(
                lambda s=session: (
                    np.linalg.norm(s.hand.handle.position - rig.latest.tool_pos) < 2e-3
                ),
                10,
                "the handle on the tool",
            )
        page.wait_for_timeout(300)  # a UI tick or two
        door = TASKS[task].door
        for name, adr in arm._door_qadr.items():
            drawn = float(arm.data.qpos[adr])
            if name == door:  # the task's door as the twin has it (it may be swinging)
                assert abs(drawn - rig.latest.truth["door_angle"]) < 0.1, (task, drawn)
            else:  # the other door closed, as the twin's reset left it
                assert drawn == 0.0, (task, name, drawn)
    assert float(arm.data.qpos[arm._door_qadr["knob"]]) == 0.0  # not left drawn open
    shot(page, "reset-follows")
