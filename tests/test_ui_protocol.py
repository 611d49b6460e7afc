"""The editor over viser's own protocol, several raw websocket clients at once (no browser).

Reproductions of issue 10: two clients clicking **Add constraint** 40 times each, 20 ms apart,
froze every tab for good (1 of 80 clicks took effect); a path typed into *Session file* could
write anywhere. One editor serves the whole module.
"""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pytest
from browser import free_port
from editor_fixtures import make_controller
from scipy.spatial.transform import Rotation
from viser_client import ViserClient

from arc_editor.ui.app import EditorApp
from arc_editor.ui.skill_controller import HOLOGRAM_ROOT
from arc_editor.ui.skill_nodes import GHOSTS_NODE, bounding_sphere

CLICKS = 40
PERIOD_S = 0.020
TIMEOUT_S = 60.0


@pytest.fixture(scope="module")
def workspace(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("workspace")


@pytest.fixture(scope="module")
def app(workspace: Path) -> Iterator[EditorApp]:
    controller = make_controller()
    editor_app = EditorApp(controller, port=free_port(), workspace=workspace)
    yield editor_app
    editor_app.stop()


def constraint_count(app: EditorApp) -> int:
    return app.controller.owner.call(lambda: len(app.controller.skill.editor.draft.constraints))


def hammer(client: ViserClient, label: str, clicks: int, period: float) -> None:
    uuid = client.find_gui(label)
    for _ in range(clicks):
        client.click(uuid)
        time.sleep(period)


def hammer_together(
    clients: tuple[ViserClient, ...], label: str, clicks: int, period: float
) -> None:
    """Every client clicks ``label`` ``clicks`` times at once, each from its own thread."""
    threads = [
        threading.Thread(target=hammer, args=(client, label, clicks, period)) for client in clients
    ]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join(TIMEOUT_S)


def wait_for_count(app: EditorApp, done: Callable[[int], bool]) -> None:
    deadline = time.monotonic() + TIMEOUT_S
    while not done(constraint_count(app)) and time.monotonic() < deadline:
        time.sleep(0.05)
    app.controller.owner.drain()


def test_two_clients_hammering_add_constraint_lose_nothing(app: EditorApp) -> None:
    before = constraint_count(app)
    with ViserClient(app.url) as first, ViserClient(app.url) as second:
        hammer_together((first, second), "Add constraint", CLICKS, PERIOD_S)
        wait_for_count(app, lambda count: count >= before + 2 * CLICKS)
        assert constraint_count(app) == before + 2 * CLICKS  # every click, exactly once
        # and the editor still answers: a third client gets the whole GUI, the new constraints
        # included in the Constraint dropdown
        with ViserClient(app.url) as third:
            newest = app.controller.owner.call(
                lambda: list(app.controller.skill.editor.draft.constraints)[-1]
            )
            third.wait_for(
                lambda: newest in (third.gui_props("Constraint").get("options") or ()),
                timeout=TIMEOUT_S,
                what=f"{newest} offered to a new client",
            )
            assert third.gui_value("Constraint") == newest  # the last added is being edited


def test_undo_from_two_clients_is_applied_once_per_click(app: EditorApp) -> None:
    with ViserClient(app.url) as first, ViserClient(app.url) as second:
        before = constraint_count(app)
        assert before >= 10
        hammer_together((first, second), "Undo", 5, 0.0)
        wait_for_count(app, lambda count: count <= before - 10)
        assert constraint_count(app) == before - 10


@pytest.mark.parametrize("typed", ["../outside.json", "/tmp/arc-editor-outside/session.json"])
def test_save_outside_the_workspace_is_refused(app: EditorApp, workspace: Path, typed: str) -> None:
    outside = (workspace / typed).resolve()
    with ViserClient(app.url) as client:
        client.set_value("Session file", typed)
        client.click("Save")
        note = client.wait_for(
            lambda: next(
                (n for n in client.notifications() if "outside the workspace" in n.body), None
            ),
            timeout=TIMEOUT_S,
            what="a refusal",
        )
        assert note.title == "Action failed"
    assert not outside.exists() and not outside.parent.joinpath("session.skill.json").exists()
    assert not Path("/tmp/arc-editor-outside").exists()  # no directory created outside
    assert app.controller.owner.call(lambda: app.controller.skill.session_path) is None


def test_save_inside_the_workspace_names_the_full_path(app: EditorApp, workspace: Path) -> None:
    with ViserClient(app.url) as client:
        client.set_value("Session file", "sessions/mine.json")
        client.click("Save")
        note = client.wait_for(
            lambda: next((n for n in client.notifications() if n.title == "Saved"), None),
            timeout=TIMEOUT_S,
            what="Saved",
        )
    target = workspace.resolve() / "sessions" / "mine.json"
    assert note.body == str(target)
    assert json.loads(target.read_text())["schema"] == "arc-editor/session"


def ghost_centre(app: EditorApp, row: int) -> np.ndarray:
    """Where a ghost's pick sphere is centred (as the editor computes it)."""
    table = app.controller.owner.call(app.controller.skill.ghost_table)
    centre, _ = bounding_sphere(app.renderer.gripper_mesh()[0])
    ghost = table[row]
    scale = ghost.scale
    rotation = Rotation.from_quat(np.roll(ghost.quaternion_wxyz, -1)).as_matrix()
    return ghost.position + scale * rotation @ centre


def isolated_rows(app: EditorApp, count: int) -> tuple[int, int]:
    """The two ghosts farthest from any other (overlapping ghosts make an ambiguous target),
    in keyframe order."""
    centres = np.array([ghost_centre(app, row) for row in range(count)])
    gaps = np.linalg.norm(centres[:, None] - centres[None], axis=2)
    np.fill_diagonal(gaps, np.inf)
    first, last = sorted(int(r) for r in np.argsort(gaps.min(axis=1))[-2:])
    return first, last


def click_ghost(client: ViserClient, app: EditorApp, row: int, modifier: str | None) -> None:
    """Click the ghost mesh itself: a camera ray towards that ghost from just in front of it
    (ghosts behind one another along a longer ray: the nearest is picked, as it is drawn)."""
    target = ghost_centre(app, row)
    direction = target - np.array([1.6, 1.2, 1.2])
    direction /= np.linalg.norm(direction)
    client.click_scene(
        GHOSTS_NODE,
        ray_origin=(target - 0.02 * direction).tolist(),
        ray_direction=direction.tolist(),
        modifier=modifier,
    )


def test_clicking_a_ghost_selects_its_keyframe_and_shift_extends(app: EditorApp) -> None:
    skill = app.controller.skill
    table = app.controller.owner.call(skill.ghost_table)
    first, last = isolated_rows(app, len(table))
    with ViserClient(app.url) as client:
        click_ghost(client, app, first, None)
        client.wait_for(
            lambda: app.controller.owner.call(lambda: skill.selected) == table[first].keyframe,
            timeout=TIMEOUT_S,
            what="the clicked keyframe selected",
        )
        click_ghost(client, app, last, "shift")
        client.wait_for(
            lambda: client.gui_value("To") == table[last].keyframe,
            timeout=TIMEOUT_S,
            what=f"shift-click extends From–To to {table[last].keyframe}",
        )
        assert client.gui_value("From") == table[first].keyframe
        assert app.controller.owner.call(lambda: skill.selected) == table[first].keyframe
        # a ray that passes no ghost changes nothing
        client.click_scene(GHOSTS_NODE, ray_origin=(0, 0, 3), ray_direction=(0, 0, 1))
        app.controller.owner.drain()
        assert app.controller.owner.call(lambda: skill.selected) == table[first].keyframe


def test_clicking_a_hologram_selects_its_constraint(app: EditorApp) -> None:
    skill = app.controller.skill
    owner = app.controller.owner
    keyframe = next(g.keyframe for g in owner.call(skill.ghost_table) if g.constraints)
    owner.call(lambda: (skill.select_keyframe(keyframe), skill.edit_constraint(None)))
    app.sync()
    shown = owner.call(
        lambda: sorted(n for n in app.controller.state.nodes if n.startswith(HOLOGRAM_ROOT + "/"))
    )
    assert shown, "the selected keyframe shows its constraints' holograms"
    constraint_id = shown[0].split("/")[2]
    with ViserClient(app.url) as client:
        client.click_scene(shown[0])
        client.wait_for(
            lambda: client.gui_value("Constraint") == constraint_id,
            timeout=TIMEOUT_S,
            what="the clicked hologram's constraint chosen for editing",
        )
    assert owner.call(lambda: skill.editing) == constraint_id


@pytest.fixture(scope="module")
def teleop_app(tmp_path_factory: pytest.TempPathFactory) -> Iterator[EditorApp]:
    from arc_editor.constraints import ConstraintSet
    from arc_editor.paths import CONSTRAINTS_DIR
    from arc_editor.robot import Sawyer
    from arc_editor.scene import load_scene
    from arc_editor.ui.controller import EditorController

    controller = EditorController(
        Sawyer(),
        load_scene("mailbox"),
        [],
        teleop_constraints=ConstraintSet.load(CONSTRAINTS_DIR / "mailbox.json"),
        demo_dir=tmp_path_factory.mktemp("kept"),
    )
    editor_app = EditorApp(controller, port=free_port())
    yield editor_app
    editor_app.stop()


def test_no_event_is_lost_while_teleop_runs(teleop_app: EditorApp) -> None:
    """Before, events arriving while the 200 Hz loop's state was mirrored were dropped (the
    first Record did nothing, an untick bounced back)."""
    teleop = teleop_app.controller.teleop
    owner = teleop_app.controller.owner
    calls: list[bool] = []
    real = teleop.set_gripper

    def counted(open_: bool) -> None:
        calls.append(bool(open_))
        real(open_)

    teleop.set_gripper = counted  # type: ignore[method-assign]
    with ViserClient(teleop_app.url) as client:
        client.set_value("Teleop", True, kind="GuiCheckbox")
        client.wait_for(lambda: owner.call(lambda: teleop.active), timeout=TIMEOUT_S, what="on")
        for index in range(30):  # a burst of clicks (open → closed → …) while the loop runs
            client.set_value("Gripper", index % 2 == 1)
        client.wait_for(
            lambda: not client.gui("Record").disabled, timeout=TIMEOUT_S, what="Record enabled"
        )
        client.click("Record")
        client.wait_for(
            lambda: owner.call(lambda: teleop.recorder.recording),
            timeout=TIMEOUT_S,
            what="the first Record records",
        )
        client.set_value("Teleop", False, kind="GuiCheckbox")
        client.wait_for(
            lambda: not owner.call(lambda: teleop.active), timeout=TIMEOUT_S, what="off"
        )
        owner.drain()
        assert calls == [index % 2 == 1 for index in range(30)]  # each once, in order
        assert owner.call(lambda: teleop.gripper_open) is True
        teleop_box = client.find_gui("Teleop", "GuiCheckbox")
        client.wait_for(lambda: client.gui_value(teleop_box) is False, timeout=TIMEOUT_S)


def test_frame_selection_turns_only_the_clicking_tabs_camera(app: EditorApp) -> None:
    skill = app.controller.skill
    owner = app.controller.owner
    keyframe = owner.call(skill.drawn_keyframes)[3]
    owner.call(lambda: skill.select_keyframe(keyframe))
    ghost = next(g for g in owner.call(skill.ghost_table) if g.keyframe == keyframe)
    with ViserClient(app.url) as clicking, ViserClient(app.url) as other:
        clients = app.server.get_clients()
        before = {cid: np.array(c.camera.look_at) for cid, c in clients.items()}
        clicking.click("Frame selection")

        def framed() -> bool:
            looks = [np.array(c.camera.look_at) for c in app.server.get_clients().values()]
            return any(np.allclose(look, ghost.position, atol=1e-6) for look in looks)

        clicking.wait_for(framed, timeout=TIMEOUT_S, what="a camera looking at the keyframe")
        moved = [
            cid
            for cid, c in app.server.get_clients().items()
            if not np.allclose(np.array(c.camera.look_at), before.get(cid, np.zeros(3)))
        ]
        assert len(moved) == 1  # the other tab keeps its view
        del other


def test_the_panel_is_modes_with_help_first(app: EditorApp, teleop_app: EditorApp) -> None:
    """Skill, Plan (and Teleop when the task has constraints) and Scene are tabs, not one long
    panel; the three-line Help sits above them."""
    for editor_app, modes in ((app, ("Skill", "Plan", "Scene")), (teleop_app, ("Teleop", "Scene"))):
        with ViserClient(editor_app.url) as client:
            (group,) = client.guis("GuiTabGroup")
            assert tuple(group.props["_tab_labels"]) == modes
            assert client.has_gui("Help")
            labels, ids = group.props["_tab_labels"], group.props["_tab_container_ids"]
            containers = dict(zip(labels, ids, strict=True))
            folder = client.gui(client.find_gui("Scene", "GuiFolder"))
            assert folder.container_uuid == containers["Scene"]


def test_a_kept_recording_is_listed_for_review(teleop_app: EditorApp) -> None:
    """Before, a kept demonstration never appeared under Demonstrations or Playback."""
    teleop = teleop_app.controller.teleop
    owner = teleop_app.controller.owner
    with ViserClient(teleop_app.url) as client:
        assert client.has_gui("Play") and client.gui("Play").disabled  # nothing to play yet
        teleop.enable(True)
        teleop.record()
        position, quaternion = teleop.tong
        for step in range(5):
            teleop.set_tong(position + np.array([0.0, 0.0, 0.01 * step]), quaternion)
        deadline = time.monotonic() + TIMEOUT_S  # the 20 Hz recorder needs a few frames
        while owner.call(lambda: teleop.recorder.n_frames) < 5 and time.monotonic() < deadline:
            time.sleep(0.05)
        teleop.stop()
        path = teleop.keep()
        name = path.stem.removesuffix(".json")
        label = f"1: {name}"
        client.wait_for(
            lambda: label in (client.gui_props("Demo").get("options") or ()),
            timeout=TIMEOUT_S,
            what="the kept demo offered to Playback",
        )
        client.wait_for(
            lambda: any(
                name in str(c.props.get("_markdown", "")) for c in client.guis("GuiMarkdown")
            ),
            timeout=TIMEOUT_S,
            what="the kept demo in the Demonstrations table",
        )
        client.wait_for(lambda: not client.gui("Play").disabled, timeout=TIMEOUT_S)
        box = client.find_gui("Show path", "GuiCheckbox")
        assert client.gui_value(box) is True
        client.set_value(box, False)  # its path can be hidden like any demonstration's
        node = f"/demos/00_{name}/path"
        client.wait_for(
            lambda: not owner.call(lambda: teleop_app.controller.state[node].visible),
            timeout=TIMEOUT_S,
            what="the kept demo's path hidden",
        )
        teleop.enable(False)
