"""The renderer really emits viser scene messages for the scene state (no browser needed)."""

from __future__ import annotations

import socket
from collections.abc import Iterator

import pytest

from arc_editor.ui.app import EditorApp
from arc_editor.ui.controller import EditorController
from arc_editor.workspace import open_workspace


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


@pytest.fixture(scope="module")
def app() -> Iterator[EditorApp]:
    workspace = open_workspace()
    controller = EditorController(workspace.robot, workspace.scene, workspace.demos)
    editor = EditorApp(controller, port=free_port())
    yield editor
    editor.stop()


def emitted(app: EditorApp) -> dict[str, list[str]]:
    """Scene-node names in viser's broadcast buffer, grouped by message type."""
    buffer = app.server._websock_server.get_message_buffer()
    names: dict[str, list[str]] = {}
    for message in list(buffer.message_from_id.values()):
        name = getattr(message, "name", None)
        if isinstance(name, str):
            names.setdefault(type(message).__name__, []).append(name)
    return names


def test_binds_localhost_by_default(app: EditorApp) -> None:
    assert app.url.startswith("http://127.0.0.1:")


def test_every_state_node_is_sent(app: EditorApp) -> None:
    sent = {name for names in emitted(app).values() for name in names}
    for node in app.controller.state.nodes:
        assert node in sent, f"{node} was never sent to viser"
    robot_meshes = [n for n in sent if n.startswith("/robot/") and "right_l" in n]
    assert len(robot_meshes) >= 7, "the Sawyer's link meshes are missing"
    assert any("gripper" in n or "finger" in n for n in sent), "the gripper is missing"


def test_playback_updates_only_the_robot(app: EditorApp) -> None:
    before = app.renderer.draw_count
    app.controller.seek(30)
    app.sync()
    assert app.renderer.draw_count - before == 1  # the robot node, nothing else redrawn


def test_hiding_a_demo_path_is_a_visibility_update(app: EditorApp) -> None:
    name = next(n for n in app.controller.state.nodes if n.startswith("/demos/"))
    handle = app.renderer._handles[name]
    app.controller.set_demo_visible(0, False)
    app.sync()
    assert app.renderer._handles[name] is handle and not handle.visible
    app.controller.set_demo_visible(0, True)
    app.sync()
    assert handle.visible
