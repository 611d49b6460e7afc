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

import pytest
from browser import free_port
from editor_fixtures import make_controller
from viser_client import ViserClient

from arc_editor.ui.app import EditorApp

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
def test_save_outside_the_workspace_is_refused(
    app: EditorApp, workspace: Path, typed: str
) -> None:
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
