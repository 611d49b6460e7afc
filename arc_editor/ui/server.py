"""The editor's viser server before anything is drawn, so ``serve`` can answer at once.

Loading the robot's meshes, the GUI and the skill takes seconds; a page opened before they are in
gets each scene node and widget as it is added (viser streams them). Importing this module costs
only viser and the request guard, not the editor's widgets or the learning stack.
"""

from __future__ import annotations

from collections.abc import Sequence

from arc_editor.ui.guard import GuardedServer, open_server

CAMERA_POSITION = (2.1, 1.5, 1.1)
CAMERA_LOOK_AT = (0.55, 0.0, -0.1)


def start_server(
    host: str = "127.0.0.1",
    port: int = 8080,
    *,
    allow_origins: Sequence[str] = (),
    token: str | None = None,
) -> GuardedServer:
    """The guarded viser server with the editor's theme and first camera, nothing drawn yet."""
    guarded = open_server(host, port, allow_origins=allow_origins, token=token)
    server = guarded.server
    server.gui.configure_theme(titlebar_content=None, dark_mode=False)
    server.scene.set_up_direction("+z")
    server.initial_camera.position = CAMERA_POSITION
    server.initial_camera.look_at = CAMERA_LOOK_AT
    return guarded
