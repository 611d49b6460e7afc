"""End to end in headless Chromium: the page shows the Sawyer and the GUI talks to the server."""

from __future__ import annotations

import io
import re
from pathlib import Path

import numpy as np
import pytest
from browser import browser_page, require_chromium, serve, wait_for_view, wait_until
from PIL import Image

pytestmark = [pytest.mark.slow, pytest.mark.browser]


def red_pixels(png: bytes) -> int:
    """Pixels of the Sawyer's red (the arm links) in a screenshot."""
    image = np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)
    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    return int(np.sum((r > 150) & (g < 90) & (b < 90)))


def test_page_shows_robot_and_play_button_reaches_the_server(tmp_path: Path) -> None:
    require_chromium()
    with serve() as (url, _process), browser_page() as page:
        page.goto(url)
        wait_for_view(page)
        # The robot meshes stream in after the canvas: wait until the arm is drawn.
        shots: list[bytes] = []

        def robot_visible() -> bool:
            shots.append(page.screenshot())
            return red_pixels(shots[-1]) > 2000

        assert wait_until(robot_visible, timeout=60, period=1.0), (
            f"robot not drawn: {red_pixels(shots[-1])} red pixels"
        )
        (tmp_path / "editor.png").write_bytes(shots[-1])

        page.get_by_role("tab", name="Scene").click()  # playback lives in the Scene mode
        status = page.get_by_text(re.compile(r"frame \d+/\d+"))
        assert "frame 1/" in status.inner_text()
        page.get_by_role("button", name="Play").click()

        def frame_advanced() -> bool:
            match = re.search(r"frame (\d+)/", status.inner_text())
            return bool(match) and int(match.group(1)) > 5

        assert wait_until(frame_advanced, timeout=20), status.inner_text()
        assert page.get_by_role("button", name="Pause").is_visible()


def test_port_in_use_moves_to_the_next_free_port() -> None:
    require_chromium()
    with serve() as (first_url, _a):
        port = int(first_url.rsplit(":", 1)[1])
        with serve("--port", str(port)) as (second_url, _b):
            assert second_url != first_url
            assert int(second_url.rsplit(":", 1)[1]) > port
