"""In headless Chromium, the interactions a person relies on besides picking ghosts (issue 11):
click a hologram, arrow keys in a slider's box, Teleop on and off, a burst of clicks while the
IK loop runs, and record → keep → listed → ticked out → undo.

One editor (the default pouring skill with Teleop) and one browser serve the whole module; the
tests run in file order and each leaves the editor as a person would (Teleop off at the end).
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest
from browser import (
    CHROMIUM,
    CHROMIUM_ARGS,
    canvas_pixels,
    free_port,
    project,
    require_chromium,
    wait_for_view,
    wait_until,
)
from editor_fixtures import make_controller

from arc_editor.ui.app import EditorApp
from arc_editor.ui.scene_nodes import ROBOT_NODE, robot_node
from arc_editor.ui.teleop_controller import ERROR_LABEL

pytestmark = [pytest.mark.slow, pytest.mark.browser]
TIMEOUT_S = 30.0


@pytest.fixture(scope="module")
def app(tmp_path_factory: pytest.TempPathFactory) -> Iterator[EditorApp]:
    require_chromium()
    controller = make_controller(teleop_dir=tmp_path_factory.mktemp("kept"))
    editor_app = EditorApp(controller, port=free_port())
    yield editor_app
    editor_app.stop()


@pytest.fixture(scope="module")
def page(app: EditorApp) -> Iterator[Any]:
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(
            executable_path=str(CHROMIUM), headless=True, args=CHROMIUM_ARGS
        )
        try:
            tab = browser.new_page(viewport={"width": 1280, "height": 800})
            tab.set_default_timeout(60_000)
            tab.goto(app.url)
            wait_for_view(tab)
            assert wait_until(lambda: len(app.server.get_clients()) == 1, TIMEOUT_S)
            tab.wait_for_timeout(5000)  # meshes streamed and drawn
            yield tab
        finally:
            browser.close()


def camera_of(app: EditorApp) -> Any:
    return next(iter(app.server.get_clients().values())).camera


def call(app: EditorApp, fn: Any) -> Any:
    return app.controller.owner.call(fn)


def test_clicking_a_hologram_selects_its_constraint(app: EditorApp, page: Any) -> None:
    """A height plane applied to keyframe 6 is drawn while 6 is selected; with another
    constraint in the Constraints folder, clicking the plane brings it back there."""
    skill = app.controller.skill
    skill.select_keyframe(6)
    cid = skill.add_constraint("height")
    skill.apply_constraint(cid, 6)
    skill.edit_constraint("upright")
    plane = f"/holograms/{cid}/plane"
    assert wait_until(lambda: plane in app.controller.state, TIMEOUT_S)
    page.wait_for_timeout(1500)  # drawn in the browser
    node = call(app, lambda: app.controller.state[plane])
    extent = float(node.params["dimensions"][0])
    camera = camera_of(app)
    box = page.locator("canvas").first.bounding_box()
    scale = box["width"] / camera.image_width
    ghosts = [project(camera, g.position) for g in call(app, skill.ghost_table)]
    best, best_gap = None, 0.0
    for dx in np.linspace(-0.4, 0.4, 9) * extent:
        for dy in np.linspace(-0.4, 0.4, 9) * extent:
            pixel = project(camera, np.asarray(node.position) + np.array([dx, dy, 0.0]))
            if pixel is None or not (0 < pixel[0] < 0.6 * camera.image_width):
                continue
            gap = min(np.hypot(pixel[0] - g[0], pixel[1] - g[1]) for g in ghosts if g)
            if gap > best_gap:
                best, best_gap = pixel, gap
    assert best is not None and best_gap > 25, "no clear spot on the plane to click"
    page.mouse.click(box["x"] + best[0] * scale, box["y"] + best[1] * scale)
    assert wait_until(lambda: skill.editing == cid, TIMEOUT_S), skill.editing
    chooser = page.get_by_role("combobox", name="Constraint")
    assert wait_until(lambda: chooser.input_value() == cid, TIMEOUT_S)
    skill.delete_constraint(cid)


def hold(page: Any, key: str) -> None:
    """Hold ``key`` as a person would, then let the camera settle and reach the server."""
    page.keyboard.down(key)
    page.wait_for_timeout(800)
    page.keyboard.up(key)
    page.wait_for_timeout(800)


def test_arrow_keys_in_a_slider_box_step_it_and_leave_the_camera_alone(
    app: EditorApp, page: Any
) -> None:
    """The number box beside every slider takes the arrow keys; the slider's handle cannot
    (viser 1.1.1 orbits the camera unless focus is in an INPUT, TEXTAREA or SELECT, and offers no
    option: README, *Keyboard*). The keys reach the box (its value steps) and the camera the
    server sees stays put."""
    page.get_by_role("tab", name="Scene").click()
    number = page.get_by_text("Frame", exact=True).locator(
        "xpath=following::input[@type='text' or not(@type)][1]"
    )
    number.click()
    before = np.array(camera_of(app).position)
    frame = app.controller.playback.frame
    for _ in range(3):
        number.press("ArrowUp")
    assert wait_until(lambda: app.controller.playback.frame == frame + 3, TIMEOUT_S)
    hold(page, "ArrowRight")  # moves the caret, not the camera
    hold(page, "ArrowDown")
    assert np.allclose(camera_of(app).position, before, atol=1e-6)
    assert app.controller.playback.frame == frame + 2


def test_teleop_on_then_off_restores_the_arm(app: EditorApp, page: Any) -> None:
    teleop = app.controller.teleop
    page.get_by_role("tab", name="Teleop").click()
    page.mouse.move(5, 5)
    page.wait_for_timeout(500)
    before = canvas_pixels(page.screenshot())
    page.get_by_role("checkbox", name="Teleop").check()
    assert wait_until(lambda: teleop.active, TIMEOUT_S)
    assert wait_until(lambda: ERROR_LABEL in app.controller.state, TIMEOUT_S)
    assert wait_until(lambda: app.controller.state[ROBOT_NODE].color is not None, TIMEOUT_S)
    page.wait_for_timeout(1500)
    during = canvas_pixels(page.screenshot())
    page.get_by_role("checkbox", name="Teleop").uncheck()
    assert wait_until(lambda: not teleop.active, TIMEOUT_S)
    node = call(app, lambda: app.controller.state[ROBOT_NODE])
    plain = robot_node(node.params["q"], node.params["gripper"])
    assert (node.color, node.opacity, set(node.params)) == (
        plain.color,
        plain.opacity,
        set(plain.params),
    )  # its own colours, no tint
    assert ERROR_LABEL not in app.controller.state  # no floating "0 mm"
    page.wait_for_timeout(1500)
    after = canvas_pixels(page.screenshot())

    def tinted(view: np.ndarray) -> int:
        """Pixels of the teleop tint (a saturated green; the pale ghosts are not)."""
        r, g, b = view[..., 0], view[..., 1], view[..., 2]
        return int(np.count_nonzero((g > 120) & (g > r + 70) & (g > b + 50)))

    assert tinted(during) > 2000 + tinted(before), "the arm was not tinted in Teleop"
    assert tinted(after) < tinted(before) + 300, "the arm kept the teleop tint"


def test_a_burst_of_clicks_while_teleop_runs_is_applied_exactly_once_each(
    app: EditorApp, page: Any
) -> None:
    """Before, events arriving during the loop's GUI sync were dropped. Every event the server
    receives is applied once, in order, and the page ends showing the state applied. (viser's
    client sends at most one GUI update per 50 ms, the latest; with software WebGL busy drawing
    the moving arm, the page handles queued clicks together, so 15 clicks reach the server as
    fewer events — 5 here. README, *Keyboard and clicks*.)"""
    teleop = app.controller.teleop
    panel = app.teleop_panel
    assert panel is not None
    page.get_by_role("tab", name="Teleop").click()
    page.get_by_role("checkbox", name="Teleop").check()
    assert wait_until(lambda: teleop.active, TIMEOUT_S)
    received: list[bool] = []
    applied: list[bool] = []
    original_begin, original_set = app.pending.begin, teleop.set_gripper

    def arrived(widget: Any) -> None:
        if widget is panel.gripper:
            received.append(bool(widget.value))
        original_begin(widget)

    def counted(open_: bool) -> None:
        applied.append(bool(open_))
        original_set(open_)

    app.pending.begin = arrived  # type: ignore[method-assign]
    teleop.set_gripper = counted  # type: ignore[method-assign]
    try:
        gripper = page.get_by_role("checkbox", name="Gripper")
        box = gripper.bounding_box()
        clicks = 15
        for _ in range(clicks):  # a person clicking fast, while the IK loop redraws the arm
            page.mouse.click(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
            page.wait_for_timeout(150)
        settled, seen, deadline = time.monotonic(), -1, time.monotonic() + TIMEOUT_S
        # wait until the client's last (throttled) send has come: 1 s without a new event
        while time.monotonic() - settled < 1.0 and time.monotonic() < deadline:
            if len(received) != seen:
                settled, seen = time.monotonic(), len(received)
            time.sleep(0.05)
        assert wait_until(lambda: len(received) > 0 and len(applied) == len(received), TIMEOUT_S)
        assert applied == received  # none dropped, none doubled, in order
        final = gripper.is_checked()
        assert wait_until(lambda: teleop.gui_state()["gripper_open"] == final, TIMEOUT_S)
        assert applied[-1] == final
    finally:
        app.pending.begin = original_begin  # type: ignore[method-assign]
        teleop.set_gripper = original_set  # type: ignore[method-assign]
        page.get_by_role("checkbox", name="Teleop").uncheck()
        assert wait_until(lambda: not teleop.active, TIMEOUT_S)


def test_record_keep_then_tick_out_and_undo(app: EditorApp, page: Any) -> None:
    """A kept recording is listed and learnt from; ticking it out relearns with a summary;
    Undo ticks it back in with the model that had it."""
    ctl = app.controller
    teleop, skill = ctl.teleop, ctl.skill
    count = len(ctl.demos)
    page.get_by_role("tab", name="Teleop").click()
    page.get_by_role("checkbox", name="Teleop").check()
    assert wait_until(lambda: teleop.active, TIMEOUT_S)
    page.get_by_role("button", name="Record").click()
    assert wait_until(lambda: call(app, lambda: teleop.recorder.recording), TIMEOUT_S)
    position, quaternion = teleop.tong
    for step in range(10):  # what dragging the tong gizmo does
        teleop.set_tong(position + np.array([0.0, -0.01 * step, 0.01 * step]), quaternion)
        time.sleep(0.05)
    page.get_by_role("button", name="Stop").click()
    assert wait_until(lambda: teleop.pending is not None, TIMEOUT_S)
    name = teleop.pending.name
    page.get_by_role("button", name="Keep").click()
    assert wait_until(lambda: len(ctl.demos) == count + 1, TIMEOUT_S)
    assert wait_until(lambda: len(skill.editor.model.demos) == count + 1, 60)
    page.get_by_role("checkbox", name="Teleop").uncheck()
    assert wait_until(lambda: not teleop.active, TIMEOUT_S)

    page.get_by_role("tab", name="Scene").click()
    page.get_by_role("combobox", name="Demo").click()
    page.get_by_role("option", name=f"{count + 1}: {name}").click()
    assert wait_until(lambda: ctl.playback.index == count, TIMEOUT_S)
    training = page.get_by_role("checkbox", name="In training")
    assert wait_until(training.is_checked, TIMEOUT_S)
    table = page.get_by_role("table").first
    assert name in table.inner_text()
    with_it = skill.editor.model
    training.uncheck()
    assert wait_until(lambda: skill.editor.model is not with_it, 60)
    summary = page.get_by_text(f"(−{name})").first
    assert wait_until(summary.is_visible, TIMEOUT_S)  # the Relearnt notification
    assert "keyframes" in summary.inner_text()

    page.get_by_role("tab", name="Skill").click()
    page.get_by_role("button", name="Undo").click()
    assert wait_until(lambda: skill.editor.model is with_it, TIMEOUT_S)
    page.get_by_role("tab", name="Scene").click()
    assert wait_until(training.is_checked, TIMEOUT_S)
