"""A UI port already taken: the studio says where its browser UI went (no browser needed)."""

from __future__ import annotations

import logging
import socket

from studio.ui.service import UiService


def test_a_taken_ui_port_is_named_with_the_port_used_instead(ui_studio, caplog) -> None:
    studio, first = ui_studio
    taken = int(first.url.rsplit(":", 1)[1])
    second = UiService(studio, "127.0.0.1", taken)
    with caplog.at_level(logging.INFO, logger="studio.ui.service"):
        second.start()
    try:
        port = int(second.url.rsplit(":", 1)[1])
        assert port != taken
        assert f"UI port {taken} is taken; the browser UI is on {second.url} instead" in caplog.text
        with socket.create_connection(("127.0.0.1", port), timeout=5):
            pass  # it serves there
    finally:
        second.stop()
