"""Helpers for browser tests: run `arc-editor serve` and drive Debian's Chromium with Playwright."""

from __future__ import annotations

import os
import re
import shutil
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import pytest

CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
]


def require_chromium() -> None:
    if not CHROMIUM.exists():
        pytest.skip("Debian chromium not installed (/usr/bin/chromium); `apt-get install chromium`")
    pytest.importorskip("playwright.sync_api", reason="playwright (pip) not installed")


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def arc_editor_command(*args: str) -> list[str]:
    exe = shutil.which("arc-editor", path=str(Path(sys.executable).parent)) or "arc-editor"
    return [exe, "serve", "--port", str(free_port()), *args]


@contextmanager
def serve(*args: str, timeout: float = 60.0) -> Iterator[tuple[str, subprocess.Popen[str]]]:
    """Start ``arc-editor serve ARGS`` and yield the URL it printed."""
    with run_server(arc_editor_command(*args), timeout=timeout) as started:
        yield started


@contextmanager
def run_server(
    command: list[str], *, timeout: float = 60.0, pattern: str = r"serving at (http://\S+)"
) -> Iterator[tuple[str, subprocess.Popen[str]]]:
    """Start a server process and yield the URL it prints (matched by ``pattern``)."""
    process = subprocess.Popen(
        command,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )
    lines: list[str] = []
    found = threading.Event()
    url: list[str] = []

    def reader() -> None:
        assert process.stdout is not None
        for line in process.stdout:
            lines.append(line)
            match = re.search(pattern, line)
            if match and not url:
                url.append(match.group(1))
                found.set()

    threading.Thread(target=reader, daemon=True).start()
    try:
        if not found.wait(timeout):
            raise AssertionError("server did not print its URL:\n" + "".join(lines))
        yield url[0], process
    finally:
        process.terminate()
        try:
            process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            process.kill()


@contextmanager
def browser_page(width: int = 1280, height: int = 800) -> Iterator[object]:
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(
            executable_path=str(CHROMIUM), headless=True, args=CHROMIUM_ARGS
        )
        try:
            page = browser.new_page(viewport={"width": width, "height": height})
            page.set_default_timeout(60_000)  # software WebGL on 2 busy cores is slow
            yield page
        finally:
            browser.close()


def wait_for_view(page: Any, timeout_ms: float = 60_000) -> None:
    """Wait until the page draws its 3D view: a canvas with a size.

    viser's page holds two canvases, the first of which stays 0 x 0, so waiting for the
    selector ``canvas`` to be visible races on which one a locator picks.
    """
    page.wait_for_function(
        "() => [...document.querySelectorAll('canvas')].some(c => c.width > 0 && c.height > 0"
        " && c.getBoundingClientRect().height > 0)",
        timeout=timeout_ms,
    )


def wait_until(predicate: object, timeout: float = 30.0, period: float = 0.25) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():  # type: ignore[operator]
            return True
        time.sleep(period)
    return False


def canvas_pixels(png: bytes) -> Any:
    """The 3D view of a screenshot (left of the control panel) as an int RGB array."""
    import io

    import numpy as np
    from PIL import Image

    image = np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)
    return image[:, : image.shape[1] * 2 // 3]


def project(camera: Any, point: Any) -> tuple[float, float] | None:
    """Pixel (in the camera's image) of a world point: viser's camera is OpenCV-like (x right,
    y down, z forward), ``wxyz``/``position`` map camera to world, ``fov`` is vertical."""
    import numpy as np
    from scipy.spatial.transform import Rotation

    rotation = Rotation.from_quat(np.roll(np.asarray(camera.wxyz), -1)).as_matrix()
    local = rotation.T @ (np.asarray(point) - np.asarray(camera.position))
    if local[2] <= 0:
        return None
    focal = 0.5 * camera.image_height / np.tan(0.5 * camera.fov)
    return (
        0.5 * camera.image_width + focal * local[0] / local[2],
        0.5 * camera.image_height + focal * local[1] / local[2],
    )
