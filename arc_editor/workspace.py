"""What a command opens: the robot, a scene and its demonstrations, with load problems listed.

``serve`` and ``snapshot`` share this so they show exactly the same thing. With no ``--demos``,
the scene's built-in demonstrations (``scenes/<scene>_demos/``) are opened.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from arc_editor.demos import find_demo_files, load_demonstrations
from arc_editor.demos.model import Demonstration
from arc_editor.errors import DemonstrationError
from arc_editor.paths import SCENES_DIR
from arc_editor.robot import Sawyer
from arc_editor.scene import Scene, load_scene

DEFAULT_SCENE = "pouring"


def builtin_demo_dir(scene_name: str) -> Path:
    """Where the project keeps the scripted demonstrations of a built-in scene."""
    return SCENES_DIR / f"{scene_name}_demos"


@dataclass
class Workspace:
    robot: Sawyer
    scene: Scene
    demos: list[Demonstration]
    load_errors: list[DemonstrationError] = field(default_factory=list)


def open_workspace(
    scene: str | Path = DEFAULT_SCENE,
    demo_paths: Sequence[str | Path] | None = None,
    robot: Sawyer | None = None,
) -> Workspace:
    """Load ``scene`` and the demonstrations (built-in ones when ``demo_paths`` is None).

    A demonstration that fails to load is reported in ``load_errors``; the others still open.
    Raises :class:`~arc_editor.errors.SceneError` if the scene itself is bad.
    """
    loaded_scene = load_scene(scene)
    if demo_paths is None:
        directory = builtin_demo_dir(loaded_scene.name)
        demo_paths = find_demo_files(directory) if directory.is_dir() else []
    demos, errors = load_demonstrations(list(demo_paths))
    return Workspace(robot or Sawyer(), loaded_scene, demos, errors)
