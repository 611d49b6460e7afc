"""End to end in headless Chromium: Teleop on in the GUI, move the tong, the robot follows."""

from __future__ import annotations

import io
from collections.abc import Iterator

import numpy as np
import pytest
from browser import browser_page, free_port, require_chromium, wait_for_view, wait_until
from PIL import Image

from arc_editor.constraints import ConstraintSet
from arc_editor.paths import CONSTRAINTS_DIR
from arc_editor.ui.app import EditorApp
from arc_editor.ui.controller import EditorController
from arc_editor.ui.scene_nodes import ROBOT_NODE
from arc_editor.workspace import open_workspace

pytestmark = [pytest.mark.slow, pytest.mark.browser]


@pytest.fixture
def app(tmp_path) -> Iterator[EditorApp]:
    require_chromium()
    workspace = open_workspace("mailbox", [])
    controller = EditorController(
        workspace.robot,
        workspace.scene,
        [],
        teleop_constraints=ConstraintSet.load(CONSTRAINTS_DIR / "mailbox.json"),
        demo_dir=tmp_path,
    )
    editor_app = EditorApp(controller, port=free_port())
    yield editor_app
    editor_app.stop()


def view(png: bytes) -> np.ndarray:
    image = np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)
    return image[:, : image.shape[1] * 2 // 3]


def test_teleop_checkbox_and_tong_move_the_robot(app: EditorApp) -> None:
    teleop = app.controller.teleop
    with browser_page(1280, 900) as page:
        page.goto(app.url)
        wait_for_view(page)
        page.get_by_role("tab", name="Teleop").click()  # the Teleop mode
        page.get_by_role("checkbox", name="Teleop").check()
        assert wait_until(lambda: teleop.active, 15)
        page.wait_for_timeout(3000)
        before = page.screenshot()
        q_before = app.controller.state[ROBOT_NODE].params["q"].copy()
        position, quaternion = teleop.tong
        # what the tong gizmo's on_update does when the user drags it
        assert teleop.set_tong(position + np.array([0.0, -0.12, 0.10]), quaternion)
        assert wait_until(
            lambda: not np.allclose(app.controller.state[ROBOT_NODE].params["q"], q_before), 15
        )
        assert wait_until(lambda: teleop.loop.latest().position_error < 0.002, 15)
        page.wait_for_timeout(3000)
        after = page.screenshot()
    moved = np.abs(view(after) - view(before)).sum(axis=2) > 30
    assert np.count_nonzero(moved) > 500, "the robot did not move on screen"
    assert "mm" in app.controller.state["/teleop/error"].params["text"]
