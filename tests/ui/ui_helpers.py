"""Playwright helpers for the viser UI: tabs, buttons, inputs and dropdowns by their
visible labels (hidden tabs keep their elements in the page, so every lookup filters
to what is visible)."""

from __future__ import annotations

import contextlib
import re
import time
from collections.abc import Callable
from pathlib import Path

TABS = ("Teach", "Replay", "Calibrate", "Train", "Evaluate", "Review")
ARTIFACTS = Path(__file__).resolve().parents[2] / "test-artifacts" / "ui"


def load(page, url: str) -> None:
    page.goto(url, timeout=180_000)
    # generous: on a loaded 2-core machine the client bundle takes minutes to start
    page.get_by_role("button", name="Take control").first.wait_for(timeout=180_000)
    page.get_by_text("Rig twin").first.wait_for(timeout=60_000)


def tab(page, name: str) -> None:
    page.get_by_role("tab", name=name).first.click()
    page.wait_for_timeout(150)


def button(page, name: str):
    return page.get_by_role("button", name=name).filter(visible=True).first


def click(page, name: str) -> None:
    button(page, name).click()


def field(page, label: str):
    """The input of the form row labelled ``label`` (viser does not link every label to
    its input, so go through the row)."""
    row = f"//label[normalize-space(text())='{label}']/ancestor::div[contains(@class,'mantine-Flex-root')][1]"
    return (
        page.locator(f"xpath={row}//*[self::input[not(@type='hidden')] or self::textarea]")
        .filter(visible=True)
        .first
    )


def fill(page, label: str, value: str) -> None:
    box = field(page, label)
    box.fill(value)
    box.press("Enter")
    page.wait_for_timeout(200)


def choose(page, label: str, option_prefix: str) -> None:
    field(page, label).click()
    page.get_by_role("option").filter(has_text=option_prefix).first.click()
    page.wait_for_timeout(200)


def wait_text(page, text: str, timeout: float = 60.0) -> None:
    page.get_by_text(text).filter(visible=True).first.wait_for(timeout=timeout * 1000)


def wait_until(cond: Callable[[], object], timeout: float = 60.0, what: str = "condition"):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = cond()
        if value:
            return value
        time.sleep(0.1)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


def shot(page, name: str) -> Path:
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    path = ARTIFACTS / f"{name}.png"
    page.screenshot(path=str(path), timeout=120_000)  # a loaded machine renders slowly
    return path


def viser_client(app, page_opener):
    """``(page, viser ClientHandle)``: open a page with ``page_opener()`` and find the
    viser client (the studio's session) it became."""
    before = set(app.sessions)
    page = page_opener()
    new = wait_until(lambda: set(app.sessions) - before, 30, "the page's viser client")
    session = app.sessions[next(iter(new))]
    wait_until(lambda: session.client.camera.image_width > 0, 120, "the page's camera")
    page.get_by_text("Rig twin").first.wait_for(timeout=120_000)
    page.wait_for_timeout(1000)  # let the panels settle (a loaded machine renders slowly)
    return page, session


def screen_point(page, client, point) -> tuple[float, float]:
    """Where world point ``point`` (3,) m appears on the page, from the camera the
    browser reports to viser (vertical fov, look-at and up) and the 3-D canvas's box."""
    import numpy as np

    cam = client.camera
    eye = np.asarray(cam.position, float)
    fwd = np.asarray(cam.look_at, float) - eye
    fwd /= np.linalg.norm(fwd)
    right = np.cross(fwd, np.asarray(cam.up_direction, float))
    right /= np.linalg.norm(right)
    up = np.cross(right, fwd)
    boxes = [c.bounding_box() for c in page.locator("canvas").all()]
    box = max((b for b in boxes if b), key=lambda b: b["width"] * b["height"])
    d = np.asarray(point, float) - eye
    depth = float(d @ fwd)
    half_h = np.tan(cam.fov / 2.0)
    ndc_x = float(d @ right) / (depth * half_h * box["width"] / box["height"])
    ndc_y = float(d @ up) / (depth * half_h)
    return box["x"] + (ndc_x + 1) / 2 * box["width"], box["y"] + (1 - ndc_y) / 2 * box["height"]


def handle_axis(session, axis: int = 0):
    """The world direction (3,) of the hand handle's arrow ``axis`` (0 x, 1 y, 2 z): the
    gizmo is drawn in the handle's own frame (the tool's orientation)."""
    import numpy as np

    w, x, y, z = np.asarray(session.hand.handle.wxyz, float)
    rot = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )
    return rot[:, axis]


def drag_hand_handle(page, session, metres: float, *, axis: int = 0, steps: int = 10):
    """Drag this page's hand handle with the mouse, as a person does: press on its arrow
    ``axis`` (0.6 of the way out) and move the mouse along the arrow's screen image by
    ``metres`` (negative: back along it). Returns the world displacement asked for (3,) m."""
    import numpy as np

    centre = np.asarray(session.hand.handle.position, float)
    direction = handle_axis(session, axis)
    grab = centre + 0.6 * session.hand.scale * direction
    x0, y0 = screen_point(page, session.client, grab)
    x1, y1 = screen_point(page, session.client, grab + metres * direction)
    page.mouse.move(x0, y0)
    page.wait_for_timeout(150)
    page.mouse.down()
    for k in range(1, steps + 1):
        page.mouse.move(x0 + (x1 - x0) * k / steps, y0 + (y1 - y0) * k / steps)
        page.wait_for_timeout(60)
    page.mouse.up()
    return metres * direction


def scripted_demo(page, store):
    """Teach a raw demo with the twin's virtual human from the Teach tab (control already
    held) and return its episode once the panel names it."""
    from backend import store as st

    tab(page, "Teach")
    click(page, "Scripted demo (virtual human)")
    page.get_by_text(re.compile(r"Raw demo \d+")).filter(visible=True).first.wait_for(
        timeout=120_000
    )
    return st.list_episodes(store, kind="raw", limit=1).items[0]


def _descendants(pid: int) -> list[int]:
    """The pids of every live process below ``pid`` (from /proc)."""
    children: dict[int, list[int]] = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            ppid = int((entry / "stat").read_text().rsplit(")", 1)[1].split()[1])
        except (OSError, IndexError, ValueError):
            continue
        children.setdefault(ppid, []).append(int(entry.name))
    out, todo = [], [pid]
    while todo:
        for child in children.get(todo.pop(), []):
            out.append(child)
            todo.append(child)
    return out


@contextlib.contextmanager
def browser_at_operator_priority():
    """Run this test's Chromium at the normal CPU priority while the block runs.

    The browser tests launch Chromium at idle priority (``chromium-niced``) so that its
    software WebGL cannot starve the studio. An operator's browser runs at the normal
    priority, though, and at idle priority any other busy process on these 2 cores holds
    back the page's cue and key presses by hundreds of ms (measured: 460-570 ms from the
    contact's snapshot to the cue showing beside one busy process, 70-150 ms quiet). A
    test that times a person's reaction runs the browser as an operator's would."""
    import os

    pids = [p for p in _descendants(os.getpid()) if _is_chromium(p)]
    changed = []
    for pid in pids:
        try:
            if os.sched_getscheduler(pid) == os.SCHED_IDLE:
                os.sched_setscheduler(pid, os.SCHED_OTHER, os.sched_param(0))
                changed.append(pid)
        except OSError:  # gone, or not ours to change: leave it as it is
            continue
    try:
        yield len(changed)
    finally:
        for pid in changed:
            with contextlib.suppress(OSError):
                os.sched_setscheduler(pid, os.SCHED_IDLE, os.sched_param(0))


def _is_chromium(pid: int) -> bool:
    try:
        return "chrom" in Path(f"/proc/{pid}/comm").read_text()
    except OSError:
        return False
