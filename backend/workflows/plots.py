"""Small scatter-and-fit plots as PNG bytes, drawn with OpenCV (no plotting library)."""

from __future__ import annotations

from collections.abc import Callable

import cv2
import numpy as np


def scatter_fit_png(
    x: np.ndarray,
    y: np.ndarray,
    fit: Callable[[np.ndarray], np.ndarray] | None,
    *,
    title: str,
    xlabel: str,
    ylabel: str,
    size: tuple[int, int] = (360, 260),
) -> bytes:
    """A PNG of points (x, y) and, if given, the curve ``fit(x)`` over their x range."""
    w, h = size
    img = np.full((h, w, 3), 255, np.uint8)
    left, right, top, bottom = 52, 12, 26, 36
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    x0, x1 = (float(x.min()), float(x.max())) if x.size else (0.0, 1.0)
    y0, y1 = (float(y.min()), float(y.max())) if y.size else (0.0, 1.0)
    if fit is not None and x.size:
        grid = np.linspace(x0, x1, 100)
        fy = fit(grid)
        y0, y1 = min(y0, float(fy.min())), max(y1, float(fy.max()))
    if x1 - x0 < 1e-12:
        x0, x1 = x0 - 1, x1 + 1
    if y1 - y0 < 1e-12:
        y0, y1 = y0 - 1, y1 + 1

    def px(xv, yv):
        u = left + (np.asarray(xv) - x0) / (x1 - x0) * (w - left - right)
        v = h - bottom - (np.asarray(yv) - y0) / (y1 - y0) * (h - top - bottom)
        return u, v

    cv2.rectangle(img, (left, top), (w - right, h - bottom), (200, 200, 200), 1)
    if y0 < 0 < y1:
        _, v0 = px(x0, 0.0)
        cv2.line(img, (left, int(v0)), (w - right, int(v0)), (225, 225, 225), 1)
    us, vs = px(x, y)
    for u, v in zip(us, vs, strict=True):
        cv2.circle(img, (int(u), int(v)), 2, (200, 120, 40), -1, cv2.LINE_AA)
    if fit is not None and x.size:
        gu, gv = px(grid, fy)
        pts = np.stack([gu, gv], axis=1).astype(np.int32)
        cv2.polylines(img, [pts], False, (40, 40, 220), 2, cv2.LINE_AA)
    font = cv2.FONT_HERSHEY_SIMPLEX
    cv2.putText(img, title, (left, 17), font, 0.45, (20, 20, 20), 1, cv2.LINE_AA)
    cv2.putText(img, xlabel, (left, h - 8), font, 0.4, (60, 60, 60), 1, cv2.LINE_AA)
    cv2.putText(img, f"{x0:.3g}", (left, h - bottom + 14), font, 0.35, (90, 90, 90), 1, cv2.LINE_AA)
    cv2.putText(
        img,
        f"{x1:.3g}",
        (w - right - 40, h - bottom + 14),
        font,
        0.35,
        (90, 90, 90),
        1,
        cv2.LINE_AA,
    )
    cv2.putText(img, f"{y1:.3g}", (2, top + 8), font, 0.35, (90, 90, 90), 1, cv2.LINE_AA)
    cv2.putText(img, f"{y0:.3g}", (2, h - bottom), font, 0.35, (90, 90, 90), 1, cv2.LINE_AA)
    cv2.putText(img, ylabel, (2, h // 2), font, 0.4, (60, 60, 60), 1, cv2.LINE_AA)
    ok, buf = cv2.imencode(".png", img)
    assert ok
    return buf.tobytes()


#: BGR colours of the sensitivity plot's series, in order.
SERIES_COLOURS = ((40, 140, 40), (40, 40, 220), (200, 120, 40), (120, 40, 160))


def sensitivity_png(
    x: list[float],
    panels: dict[str, dict[str, list[float]]],
    *,
    xlabel: str,
    nominal: float | None = None,
    panel_size: tuple[int, int] = (300, 220),
) -> bytes:
    """A PNG of one panel per key of ``panels`` (e.g. a task), each drawing its series
    (name -> one y in [0, 1] per x, e.g. success rates) against ``x``; a dashed grey
    line marks ``nominal``. Panels are laid out in two columns."""
    w, h = panel_size
    names = list(panels)
    cols = min(2, max(1, len(names)))
    rows = (len(names) + cols - 1) // cols
    img = np.full((rows * h, cols * w, 3), 255, np.uint8)
    left, right, top, bottom = 40, 10, 24, 34
    xs = np.asarray(x, float)
    x0, x1 = float(xs.min()), float(xs.max())
    if x1 - x0 < 1e-12:
        x0, x1 = x0 - 1, x1 + 1
    font = cv2.FONT_HERSHEY_SIMPLEX
    for k, name in enumerate(names):
        ox, oy = (k % cols) * w, (k // cols) * h

        def px(xv, yv, ox=ox, oy=oy):
            u = ox + left + (np.asarray(xv, float) - x0) / (x1 - x0) * (w - left - right)
            v = oy + h - bottom - np.asarray(yv, float) * (h - top - bottom)
            return u, v

        cv2.rectangle(img, (ox + left, oy + top), (ox + w - right, oy + h - bottom), (200,) * 3, 1)
        if nominal is not None and x0 <= nominal <= x1:
            u, _ = px(nominal, 0.0)
            for v in range(oy + top, oy + h - bottom, 6):
                cv2.line(img, (int(u), v), (int(u), v + 3), (150,) * 3, 1)
        for j, (series, ys) in enumerate(panels[name].items()):
            colour = SERIES_COLOURS[j % len(SERIES_COLOURS)]
            us, vs = px(xs, np.clip(np.asarray(ys, float), 0, 1))
            pts = np.stack([us, vs], axis=1).astype(np.int32)
            cv2.polylines(img, [pts], False, colour, 2, cv2.LINE_AA)
            for u, v in pts:
                cv2.circle(img, (int(u), int(v)), 3, colour, -1, cv2.LINE_AA)
            cv2.putText(
                img, series, (ox + left + 6 + 70 * j, oy + top + 14), font, 0.38, colour, 1,
                cv2.LINE_AA,
            )  # fmt: skip
        cv2.putText(img, name, (ox + left, oy + 16), font, 0.45, (20,) * 3, 1, cv2.LINE_AA)
        for yv in (0.0, 1.0):
            _, v = px(x0, yv)
            cv2.putText(
                img, f"{yv:.0%}", (ox + 2, int(v) + 4), font, 0.35, (90,) * 3, 1, cv2.LINE_AA
            )
        for xv in xs:
            u, _ = px(xv, 0.0)
            cv2.putText(
                img, f"{xv:g}", (int(u) - 8, oy + h - bottom + 14), font, 0.35, (90,) * 3, 1,
                cv2.LINE_AA,
            )  # fmt: skip
        cv2.putText(img, xlabel, (ox + left, oy + h - 6), font, 0.38, (60,) * 3, 1, cv2.LINE_AA)
    ok, buf = cv2.imencode(".png", img)
    assert ok
    return buf.tobytes()
