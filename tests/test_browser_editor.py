"""End to end in headless Chromium: select a keyframe, add a Height constraint, set its slider,
apply it, Send to Robot, and see the ghosts change (scene state and screenshot)."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from browser import (
    browser_page,
    canvas_pixels,
    free_port,
    project,
    require_chromium,
    wait_for_view,
    wait_until,
)

from arc_editor.ui.app import EditorApp
from arc_editor.ui.controller import EditorController
from arc_editor.ui.skill_nodes import GHOSTS_NODE, PICKER_NODE
from arc_editor.workspace import open_skill_editor, open_workspace

pytestmark = [pytest.mark.slow, pytest.mark.browser]


@pytest.fixture
def app() -> Iterator[EditorApp]:
    require_chromium()
    workspace = open_workspace()
    editor = open_skill_editor(workspace)
    controller = EditorController(
        workspace.robot, workspace.scene, workspace.demos, skill_editor=editor
    )
    editor_app = EditorApp(controller, port=free_port())
    yield editor_app
    editor_app.stop()


def test_height_constraint_through_the_gui_lifts_the_ghosts(app: EditorApp, tmp_path: Path) -> None:
    skill = app.controller.skill
    with browser_page(1400, 1000) as page:
        page.goto(app.url)
        wait_for_view(page)
        page.get_by_role("combobox", name="Keyframe").click()
        page.get_by_role("option", name="6 intermediate").click()
        assert wait_until(lambda: skill.selected == 6, 15)

        other_tab = page.context.browser.new_page(viewport={"width": 1400, "height": 1000})
        other_tab.set_default_timeout(60_000)  # two tabs of software WebGL on 2 busy cores
        other_tab.goto(app.url)
        wait_for_view(other_tab)
        chooser = other_tab.get_by_role("combobox", name="Constraint")
        chooser.wait_for(state="attached")  # the second tab's panel is built before the edit
        assert wait_until(lambda: len(app.server.get_clients()) == 2, 60)
        page.get_by_role("button", name="Add constraint").click()
        assert wait_until(lambda: skill.editing == "height_1", 30)
        # the other tab sees the same session: its constraint chooser shows the new constraint
        assert wait_until(lambda: chooser.input_value() == "height_1", 60)
        other_tab.close()
        assert wait_until(lambda: "/holograms/height_1/plane" in app.controller.state, 15)

        slider_box = page.get_by_text("height (m)", exact=True).locator(
            "xpath=following::input[@type='text' or not(@type)][1]"
        )
        slider_box.fill("0.3")
        slider_box.press("Enter")

        def height() -> float:
            return skill.editor.draft.constraints["height_1"].params()["reference_height"]

        assert wait_until(lambda: abs(height() - 0.3) < 1e-9, 15), height()
        to_box = page.get_by_role("textbox", name="To")
        to_box.fill("7")
        to_box.press("Enter")
        page.wait_for_timeout(500)
        page.get_by_role("button", name="Apply to keyframes").click()
        assert wait_until(lambda: "height_1" in skill.editor.draft.assignments[7], 15)
        before_ghosts = {g.keyframe: g for g in skill.ghost_table()}
        before_png = page.screenshot()

        page.get_by_role("button", name="Send to Robot").click()
        assert wait_until(lambda: not skill.editor.dirty and not skill.editor.status.running, 30), (
            skill.editor.status
        )
        page.wait_for_timeout(2500)
        after_png = page.screenshot()
        (tmp_path / "after.png").write_bytes(after_png)

    after_ghosts = {g.keyframe: g for g in skill.ghost_table()}
    for keyframe in (6, 7):
        assert after_ghosts[keyframe].position[2] >= 0.3
        assert not after_ghosts[keyframe].red
    moved = [
        k for k in (6, 7) if not np.allclose(before_ghosts[k].position, after_ghosts[k].position)
    ]
    assert moved, "no ghost moved"
    node = app.controller.state["/skill/ghosts"]
    assert 6 in node.params["keyframes"]
    difference = np.abs(canvas_pixels(after_png) - canvas_pixels(before_png)).sum(axis=2)
    assert np.count_nonzero(difference > 30) > 200, "the 3D view did not change"


def ghost_on_screen(app: EditorApp, camera: object, exclude: set[int]) -> tuple[int, tuple]:
    """A ghost whose palm projects inside the view, far (on screen) from every other ghost."""
    from scipy.spatial.transform import Rotation

    table = app.controller.owner.call(app.controller.skill.ghost_table)
    pixels = []
    for ghost in table:
        rotation = Rotation.from_quat(np.roll(ghost.quaternion_wxyz, -1)).as_matrix()
        palm = ghost.position + rotation @ np.array([0.0, 0.0, 0.03])  # solid, not the fingers
        pixels.append(project(camera, palm))
    best, best_gap = None, -1.0
    for row, pixel in enumerate(pixels):
        if pixel is None or table[row].keyframe in exclude:
            continue
        inside = 0 < pixel[0] < camera.image_width * 0.6 and 0 < pixel[1] < camera.image_height
        others = [np.hypot(pixel[0] - p[0], pixel[1] - p[1]) for p in pixels if p and p != pixel]
        gap = min(others, default=1e9)
        if inside and gap > best_gap:
            best, best_gap = row, gap
    assert best is not None, "no ghost on screen"
    return table[best].keyframe, pixels[best]


def test_clicking_a_ghost_in_the_3d_view_selects_it(app: EditorApp) -> None:
    """A person clicks a ghost (not its tiny axes) and shift-clicks another: keyframe selected,
    From–To extended. The pixel is the ghost's projection through the browser's own camera."""
    skill = app.controller.skill
    with browser_page(1280, 800) as page:
        page.goto(app.url)
        wait_for_view(page)
        assert wait_until(lambda: len(app.server.get_clients()) == 1, 30)
        page.wait_for_timeout(6000)  # meshes streamed and drawn
        camera = next(iter(app.server.get_clients().values())).camera
        box = page.locator("canvas").first.bounding_box()
        scale = box["width"] / camera.image_width
        first_view = canvas_pixels(page.screenshot())
        page.screenshot(path="/tmp/first_view.png")

        # the first view frames the skill: every ghost and the robot's base are in the 3D view
        # (left of the panel), and drawn there — the base not the background's plain colour,
        # each ghost changing its pixels against the same view with the ghosts hidden (a ghost
        # is a smooth translucent hull: its own patch can be one even colour)
        def show_ghosts(visible: bool) -> None:
            def apply() -> None:
                for name in (GHOSTS_NODE, PICKER_NODE):
                    app.controller.state.update(name, visible=visible)

            app.controller.owner.call(apply)
            app.sync()
            page.wait_for_timeout(3000)

        show_ghosts(False)
        hidden_view = canvas_pixels(page.screenshot())
        show_ghosts(True)
        table = app.controller.owner.call(skill.ghost_table)
        for row, point in enumerate([np.zeros(3), *(g.position for g in table)]):
            pixel = project(camera, point)
            assert pixel is not None
            x, y = pixel[0] * scale, pixel[1] * scale
            assert 0 < x < first_view.shape[1] and 0 < y < first_view.shape[0], (point, x, y)
            window = np.s_[int(y) - 6 : int(y) + 7, int(x) - 6 : int(x) + 7]
            patch = first_view[window].astype(int)
            if row == 0:
                assert np.ptp(patch.reshape(-1, 3), axis=0).max() > 20, ("nothing at", point)
            else:
                # the same scene and camera render the same pixels, so any change is the ghost;
                # seen through the translucent receptacle it changes them only faintly (13)
                around = np.s_[int(y) - 10 : int(y) + 11, int(x) - 10 : int(x) + 11]
                changed = np.abs(
                    first_view[around].astype(int) - hidden_view[around].astype(int)
                ).max()
                assert changed > 8, ("no ghost drawn at", point, changed)

        def click(keyframe_pixel: tuple, *, shift: bool = False) -> None:
            x, y = keyframe_pixel
            if shift:
                page.keyboard.down("Shift")
            page.mouse.click(box["x"] + x * scale, box["y"] + y * scale)
            if shift:
                page.keyboard.up("Shift")

        first, pixel = ghost_on_screen(app, camera, set())
        click(pixel)
        assert wait_until(lambda: skill.selected == first, 20), skill.selected
        second, pixel = ghost_on_screen(app, camera, {first})
        click(pixel, shift=True)
        low, high = sorted((first, second))
        panels = app.panels
        assert wait_until(
            lambda: (panels.range_from.value, panels.range_to.value) == (low, high), 20
        ), (panels.range_from.value, panels.range_to.value)
        assert skill.selected == first  # shift extends the range, the selection stays
        page.screenshot(path="/tmp/ghost_click.png")
