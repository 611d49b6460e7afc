"""The protocol-level viser test client (tests/viser_client.py) against a bare viser server."""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np
import pytest
import viser
from viser_client import NotInteractableError, ViserClient

TIMEOUT = 5.0


class Recorder:
    """Thread-safe list of callback events that can be waited on."""

    def __init__(self) -> None:
        self.events: list[Any] = []
        self._cond = threading.Condition()

    def __call__(self, event: Any) -> None:
        with self._cond:
            self.events.append(event)
            self._cond.notify_all()

    async def async_call(self, event: Any) -> None:
        self(event)

    def wait(self, count: int, timeout: float = TIMEOUT) -> list[Any]:
        with self._cond:
            if not self._cond.wait_for(lambda: len(self.events) >= count, timeout=timeout):
                raise TimeoutError(f"{len(self.events)} of {count} events after {timeout} s")
            return list(self.events)


@pytest.fixture
def server() -> Iterator[viser.ViserServer]:
    srv = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    yield srv
    srv.stop()


@pytest.fixture
def url(server: viser.ViserServer) -> str:
    return f"http://127.0.0.1:{server.get_port()}"


@pytest.fixture
def connect(url: str) -> Iterator[Callable[..., ViserClient]]:
    clients: list[ViserClient] = []

    def make(**kw: Any) -> ViserClient:
        client = ViserClient(url, timeout=TIMEOUT, **kw)
        clients.append(client)
        return client

    yield make
    for client in clients:
        assert client.errors() == []
        client.close()


def wait_registered(server: viser.ViserServer, count: int) -> None:
    """Wait until the server counts ``count`` clients (registered on their camera message)."""
    rec = Recorder()
    server.on_client_connect(rec)  # Also replays already-connected clients.
    rec.wait(count)


def test_button_clicks_are_counted(server: viser.ViserServer, connect) -> None:
    button = server.gui.add_button("Add constraint")
    clicks = Recorder()
    button.on_click(clicks)
    client = connect()
    for _ in range(20):
        client.click("Add constraint")
    events = clicks.wait(20)
    assert len(events) == 20
    assert all(e.client is not None and e.target is button for e in events)


def test_two_clients_click_concurrently_and_a_third_sees_the_gui(
    server: viser.ViserServer, connect
) -> None:
    with server.gui.add_folder("Constraints"):
        button = server.gui.add_button("Add constraint")
        server.gui.add_slider("Tolerance", min=0.0, max=1.0, step=0.01, initial_value=0.2)
    clicks = Recorder()
    button.on_click(clicks)
    first, second = connect(), connect()

    def hammer(client: ViserClient) -> None:
        for _ in range(40):
            client.click("Add constraint")

    threads = [threading.Thread(target=hammer, args=(c,)) for c in (first, second)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(TIMEOUT)
    events = clicks.wait(80)
    assert len({e.client_id for e in events}) == 2

    third = connect()
    assert third.gui_value("Tolerance") == pytest.approx(0.2)
    assert third.find_gui("Add constraint", "GuiButton", folder="Constraints")


def test_dropdown_set_value_reaches_on_update(server: viser.ViserServer, connect) -> None:
    dropdown = server.gui.add_dropdown("Skill", options=("pour", "stack", "trace"))
    updates = Recorder()
    dropdown.on_update(updates)
    client = connect()
    assert client.gui_value("Skill") == "pour"
    assert client.gui_props("Skill", "GuiDropdown")["options"] == ("pour", "stack", "trace")

    client.set_value("Skill", "stack")
    assert client.gui_value("Skill") == "stack"  # Mirrored locally, like the browser.
    (event,) = updates.wait(1)
    assert event.client is not None
    assert dropdown.value == "stack"

    with pytest.raises(ValueError, match="not an option"):
        client.set_value("Skill", "juggle")


def test_typed_inputs_are_cast_by_the_server(server: viser.ViserServer, connect) -> None:
    slider = server.gui.add_slider("Speed", min=0, max=10, step=1, initial_value=3)
    checkbox = server.gui.add_checkbox("Snap", initial_value=False)
    vector = server.gui.add_vector3("Offset", initial_value=(0.0, 0.0, 0.0))
    text = server.gui.add_text("Name", initial_value="")
    updates = Recorder()
    for handle in (slider, checkbox, vector, text):
        handle.on_update(updates.async_call)
    client = connect()
    client.set_value("Speed", 7)
    client.set_value("Snap", True)
    client.set_value("Offset", (1, 2, 3))
    client.set_value("Name", "ghost 3")
    updates.wait(4)
    assert (slider.value, checkbox.value, text.value) == (7, True, "ghost 3")
    assert vector.value == (1.0, 2.0, 3.0)
    assert client.gui_value("Offset") == (1, 2, 3)
    with pytest.raises(ValueError, match="outside"):
        client.set_value("Speed", 11)


def test_server_side_changes_reach_the_mirror(server: viser.ViserServer, connect) -> None:
    dropdown = server.gui.add_dropdown("Mode", options=("a", "b"))
    button = server.gui.add_button("Apply")
    client = connect()

    dropdown.options = ("a", "b", "c")
    dropdown.value = "c"
    button.label = "Apply now"
    button.disabled = True
    client.wait_for(lambda: client.gui_value("Mode") == "c", what="Mode == c")
    assert client.gui_props("Mode")["options"] == ("a", "b", "c")
    props = client.wait_for(lambda: client.has_gui("Apply now") and client.gui_props("Apply now"))
    assert props["disabled"] is True

    button.remove()
    client.wait_for(lambda: not client.has_gui("Apply now"), what="button removed")


def test_two_clients_see_the_same_gui_and_each_others_values(
    server: viser.ViserServer, connect
) -> None:
    with server.gui.add_folder("Scene"):
        server.gui.add_dropdown("Obstacle", options=("none", "box"))
        server.gui.add_button("Reset")
    first, second = connect(), connect()

    def layout(client: ViserClient) -> set[tuple[str, str, str | None, str]]:
        return {(g.uuid, g.kind, g.label, g.container_uuid) for g in client.guis()}

    assert layout(first) == layout(second)
    assert {g.kind for g in first.guis()} == {"GuiFolder", "GuiDropdown", "GuiButton"}

    first.set_value("Obstacle", "box")  # Rebroadcast to every client but the sender.
    second.wait_for(lambda: second.gui_value("Obstacle") == "box", what="Obstacle == box")


def test_gui_added_after_connecting_is_found_and_ambiguity_is_reported(
    server: viser.ViserServer, connect
) -> None:
    client = connect()
    assert client.guis() == []
    with server.gui.add_folder("Keyframe 1"):
        server.gui.add_button("Delete")
    with server.gui.add_folder("Keyframe 2"):
        late = server.gui.add_button("Delete")
    assert client.find_gui("Delete", folder="Keyframe 2") == late._impl.uuid
    with pytest.raises(LookupError, match="ambiguous"):
        client.find_gui("Delete")
    with pytest.raises(LookupError, match="labels present"):
        client.find_gui("Nope", timeout=0.05)


def test_disabled_or_hidden_inputs_are_refused_unless_forced(
    server: viser.ViserServer, connect
) -> None:
    button = server.gui.add_button("Plan", disabled=True)
    with server.gui.add_folder("Advanced", visible=False):
        server.gui.add_checkbox("Debug", initial_value=False)
    clicks = Recorder()
    button.on_click(clicks)
    client = connect()
    with pytest.raises(NotInteractableError, match="disabled"):
        client.click("Plan")
    with pytest.raises(NotInteractableError, match="hidden"):
        client.set_value("Debug", True)
    client.click("Plan", force=True)  # The server itself does not check `disabled`.
    assert clicks.wait(1)[0].client is not None


def test_notification_to_all_clients(server: viser.ViserServer, connect) -> None:
    clients = [connect(), connect()]
    wait_registered(server, 2)
    handles = [
        c.add_notification("Saved", "skill.json", auto_close_seconds=None)
        for c in server.get_clients().values()
    ]
    for client in clients:
        (note,) = client.wait_for(lambda c=client: c.notifications(), what="a notification")
        assert (note.title, note.body, note.active) == ("Saved", "skill.json", True)
    for handle in handles:
        handle.remove()
    for client in clients:
        client.wait_for(lambda c=client: not c.notifications(active_only=True), what="removal")


def test_no_callbacks_before_the_camera_message(server: viser.ViserServer, connect) -> None:
    dropdown = server.gui.add_dropdown("Demo", options=("1", "2", "3"))
    updates = Recorder()
    dropdown.on_update(updates.async_call)  # Awaited in message order on the event loop.
    client = connect(send_camera=False)
    client.set_value("Demo", "2")  # Changes server state but fires no callback.
    client.send_camera()
    client.set_value("Demo", "3")
    (event,) = updates.wait(1)
    assert event.target.value == "3"
    assert updates.events == [event]


def test_scene_click_transform_drag_and_node_mirror(server: viser.ViserServer, connect) -> None:
    box = server.scene.add_box("/ghost", dimensions=(0.1, 0.1, 0.1))
    clicks = Recorder()
    box.on_click(clicks)
    gizmo = server.scene.add_transform_controls("/gizmo")
    moves = Recorder()
    gizmo.on_update(moves.async_call)
    points = np.arange(12, dtype=np.float32).reshape(4, 3)
    server.scene.add_point_cloud("/cloud", points=points, colors=(255, 0, 0))
    client = connect()

    assert client.scene_node("/ghost").click_bindings  # on_click sent the click bindings.
    cloud = client.scene_node("/cloud")
    assert np.array_equal(cloud.props["points"].reshape(4, 3), points)  # Binary buffers.

    client.click_scene("/ghost", screen_pos=(0.25, 0.75))
    (click,) = clicks.wait(1)
    assert click.client is not None and click.target is box
    assert click.screen_pos == (0.25, 0.75)

    client.drag_transform("/gizmo", position=(1.0, 2.0, 3.0))
    assert [e.phase for e in moves.wait(3)] == ["start", "update", "end"]
    assert np.allclose(gizmo.position, (1.0, 2.0, 3.0))

    box.position = (0.5, 0.0, 0.0)
    client.wait_for(lambda: client.scene_node("/ghost").position == (0.5, 0.0, 0.0))
    box.remove()
    client.wait_for(lambda: client.scene_node("/ghost") is None, what="/ghost removed")
    assert ("remove", "/ghost") in client.scene_log()


def test_client_scoped_node_click_echoes_its_owner(server: viser.ViserServer, connect) -> None:
    client = connect()
    wait_registered(server, 1)
    (handle,) = server.get_clients().values()
    mine = handle.scene.add_icosphere("/mine", radius=0.1)
    clicks = Recorder()
    mine.on_click(clicks)
    node = client.wait_for(lambda: client.scene_node("/mine"), what="/mine")
    assert node.owner != ""
    client.wait_for(lambda: client.scene_node("/mine").click_bindings, what="click bindings")
    client.click_scene("/mine", instance_index=None)
    assert clicks.wait(1)[0].client is handle


def test_version_mismatch_is_refused(url: str) -> None:
    with pytest.raises(ConnectionError, match="Version mismatch"):
        ViserClient(url, version="0.0.0", timeout=TIMEOUT)
