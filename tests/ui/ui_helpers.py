"""Playwright helpers for the viser UI: tabs, buttons, inputs and dropdowns by their
visible labels (hidden tabs keep their elements in the page, so every lookup filters
to what is visible)."""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

TABS = ("Teach", "Replay", "Calibrate", "Train", "Evaluate", "Review")
ARTIFACTS = Path(__file__).resolve().parents[2] / "test-artifacts" / "ui"


def load(page, url: str) -> None:
    page.goto(url)
    page.get_by_role("button", name="Take control").first.wait_for(timeout=60_000)
    page.get_by_text("Rig twin").first.wait_for(timeout=30_000)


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
    page.screenshot(path=str(path))
    return path


def viser_client(app, page_opener):
    """``(page, viser ClientHandle)``: open a page with ``page_opener()`` and find the
    viser client (the studio's session) it became."""
    before = set(app.sessions)
    page = page_opener()
    new = wait_until(lambda: set(app.sessions) - before, 30, "the page's viser client")
    session = app.sessions[next(iter(new))]
    wait_until(lambda: session.client.camera.image_width > 0, 30, "the page's camera")
    page.get_by_text("Rig twin").first.wait_for(timeout=30_000)
    page.wait_for_timeout(1000)  # let the panels settle (a loaded machine renders slowly)
    return page, session


AXIS_RGB = {"x": (255, 32, 96), "y": (32, 223, 128), "z": (32, 128, 255)}  # the gizmo's


def _axis_pixels(page, centre, axis: str, radius: float):
    """Page pixels (N, 2) within ``radius`` px of ``centre`` drawn in the gizmo's colour
    for ``axis`` (found in a screenshot: the arrows are a few pixels wide)."""
    import io

    import numpy as np
    from PIL import Image

    img = np.asarray(Image.open(io.BytesIO(page.screenshot())).convert("RGB"), float)
    dist = np.abs(img - np.asarray(AXIS_RGB[axis], float)).sum(axis=2)
    ys, xs = np.nonzero(dist < 90)
    pts = np.stack([xs, ys], axis=1).astype(float)
    near = np.linalg.norm(pts - np.asarray(centre), axis=1) < radius
    return pts[near]


def drag_hand_handle(page, session, metres: float, *, axis: str = "x", steps: int = 10) -> None:
    """Drag this page's hand handle with the mouse along its ``axis`` arrow by about
    ``metres`` (sign: along the arrow or against it). The arrow is found on screen
    around the handle's projected centre; its length in pixels over the handle's
    scale (m) gives the drag's pixels per metre."""
    import numpy as np

    centre = np.asarray(screen_point(page, session.client, session.hand.handle.position))
    pts = _axis_pixels(page, centre, axis, 160.0)
    assert len(pts) >= 5, f"the {axis} arrow of the hand handle is not on screen near {centre}"
    off = pts - pts.mean(axis=0)
    direction = np.linalg.svd(off, full_matrices=False)[2][0]  # the arrow's screen line
    if direction @ (pts.mean(axis=0) - centre) < 0:
        direction = -direction
    along = (pts - centre) @ direction
    tip = float(np.percentile(along, 95))
    grab = pts[np.argmin(np.abs(along - 0.7 * tip))]  # a pixel on the shaft, not the tip
    px_per_m = tip / session.hand.scale
    print("DRAG", centre, len(pts), direction, tip, grab, px_per_m)
    x0, y0 = grab
    x1, y1 = grab + direction * metres * px_per_m
    page.mouse.move(x0, y0)
    page.wait_for_timeout(100)
    page.mouse.down()
    for k in range(1, steps + 1):
        page.mouse.move(x0 + (x1 - x0) * k / steps, y0 + (y1 - y0) * k / steps)
        page.wait_for_timeout(60)
    page.mouse.up()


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
