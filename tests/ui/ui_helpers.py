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
