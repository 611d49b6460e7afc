"""What a command opens: the robot, a scene and its demonstrations, with load problems listed.

``serve`` and ``snapshot`` share this so they show exactly the same thing. With no ``--demos``,
the scene's built-in demonstrations (``scenes/<scene>_demos/``) are opened, and a skill built
from them is learnt with :func:`builtin_learning_parameters`.

**Which scene is built-in** is decided by the scene file's ``"name"`` field, not by how it was
given: ``--scene pouring``, ``--scene /full/path/scenes/pouring.json`` and an edited copy of it
(still named ``pouring``) all get the shipped demonstrations, constraint sets and tong path of
``pouring``. The name is what the scene says it is the task of, and a path says nothing (an
installed package keeps its scenes deep in site-packages; users copy a scene to change it). A
scene of one's own gets none of them unless it takes a shipped scene's name; pass ``--demos``
and ``--constraints`` to override. The shipped files are found through :mod:`arc_editor.paths`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Literal

from arc_editor import paths
from arc_editor.demos import find_demo_files, load_demonstrations
from arc_editor.demos.model import Demonstration
from arc_editor.errors import ArcEditorError, DemonstrationError
from arc_editor.paths import CONSTRAINTS_DIR, SCENES_DIR
from arc_editor.robot import Sawyer
from arc_editor.scene import Scene, load_scene

if TYPE_CHECKING:
    from arc_editor.lfd.editing import SkillEditor
    from arc_editor.lfd.parameters import LearningParameters

DEFAULT_SCENE = paths.DEFAULT_SCENE


def builtin_demo_dir(scene_name: str) -> Path:
    """Where the project keeps the scripted demonstrations of a built-in scene."""
    return SCENES_DIR / f"{scene_name}_demos"


def generated_demo_dir(scene_name: str) -> Path:
    """Where ``generate-demos`` writes by default: in a checkout, the scene's built-in directory
    (that is how ``scenes/pouring_demos/`` was made); installed, ``<scene>_demos/`` in the working
    directory, never into the installed package."""
    if paths.SOURCE_CHECKOUT is not None:
        return builtin_demo_dir(scene_name)
    return Path.cwd() / f"{scene_name}_demos"


def builtin_constraints(scene_name: str) -> Path:
    """The constraint set that goes with a built-in scene's own demonstrations."""
    return CONSTRAINTS_DIR / f"{scene_name}_builtin.json"


def task_constraints(scene_name: str) -> Path:
    """A task scene's constraint set, ``constraints/<scene>.json`` (teleop annotates with it)."""
    return CONSTRAINTS_DIR / f"{scene_name}.json"


def shipped_task_file(kind: Literal["constraints", "tong"], scene_name: str, option: str) -> Path:
    """A shipped file of a task scene: its constraint set or its scripted tong path
    (``scenes/tong/<scene>.json``). A scene without one stops here, naming the ``option`` that
    gives the file instead."""
    from arc_editor.teleop.tong_path import tong_path_file

    if kind == "constraints":
        path, what = task_constraints(scene_name), "constraint set"
    else:
        path, what = tong_path_file(scene_name), "tong path"
    if not path.is_file():
        raise ArcEditorError(f"scene {scene_name!r} has no shipped {what}: give {option}")
    return path


def builtin_learning_parameters() -> LearningParameters:
    """How a skill is learnt from the built-in demonstrations: the defaults, except that
    intermediate keyframes take the constraints of their own segment (``inherit="segment"``).

    Why: under the default ``boundary_rule="both"`` the keyframe where ``upright`` ends (the pour
    starts) must satisfy ``upright`` and ``over_receptacle``, and with the default
    ``inherit="boundary"`` the intermediate keyframes of the pour inherit ``upright`` too. Every
    built-in demonstration tilts the cup 110–150° there (and is labelled ``over_receptacle``
    only, correctly), so those keyframes had no valid sample: infeasible, skipped by the
    reconstruction, drawn red, and the path cut from the last upright pose straight to the end.
    Inheriting the boundary is kept as the default because it is what repairs the cup-pour data
    (there the skipped keyframes are the poor demonstrations' spills); the built-in
    demonstrations are all good, so their pour keyframes are waypoints to keep. Only
    intermediates after a transition that ends a constraint differ between the two rules.
    """
    from arc_editor.lfd.parameters import LearningParameters

    return LearningParameters(inherit="segment")


@dataclass
class Workspace:
    robot: Sawyer
    scene: Scene
    demos: list[Demonstration]
    load_errors: list[DemonstrationError] = field(default_factory=list)
    skill_editor: SkillEditor | None = None
    builtin_demos: bool = False
    """Whether ``demos`` are the scene's own built-in demonstrations."""


def skill_constraints(
    workspace: Workspace, constraints_path: str | Path | None = None
) -> Path | None:
    """The constraint set a skill is built with (``constraints_path``, else the scene's
    built-in set when its built-in demonstrations are open), or ``None``: no skill is built."""
    if not workspace.demos:
        return None
    if constraints_path is not None:
        return Path(constraints_path)
    candidate = builtin_constraints(workspace.scene.name)
    return candidate if workspace.builtin_demos and candidate.exists() else None


def open_skill_editor(
    workspace: Workspace,
    *,
    skill_path: str | Path | None = None,
    constraints_path: str | Path | None = None,
    seed: int = 0,
    progress: Callable[[str, int, int], None] | None = None,
) -> SkillEditor | None:
    """The skill to edit: a saved one, or one built now from the workspace's demonstrations.

    With neither a skill nor a constraint file, the scene's built-in constraint set is used when
    the built-in demonstrations are open; otherwise there is no skill to edit (``None``). A skill
    built from the built-in demonstrations (with any constraint set) uses
    :func:`builtin_learning_parameters`, others the defaults.
    """
    from arc_editor.constraints import ConstraintSet
    from arc_editor.lfd import build_skill, load_skill
    from arc_editor.lfd.editing import SkillEditor

    if skill_path is not None:
        skill = load_skill(skill_path)
    else:
        constraints_path = skill_constraints(workspace, constraints_path)
        if constraints_path is None:
            return None
        skill = build_skill(
            workspace.demos,
            ConstraintSet.load(constraints_path),
            robot=workspace.robot,
            params=builtin_learning_parameters() if workspace.builtin_demos else None,
            seed=seed,
            scene_name=workspace.scene.name,
            progress=progress,
        )
    if progress is not None:
        progress("reconstructing", 0, 1)
    workspace.skill_editor = SkillEditor(skill, workspace.robot, workspace.scene)
    return workspace.skill_editor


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
    builtin = demo_paths is None
    if demo_paths is None:
        directory = builtin_demo_dir(loaded_scene.name)
        demo_paths = find_demo_files(directory) if directory.is_dir() else []
    demos, errors = load_demonstrations(list(demo_paths))
    return Workspace(robot or Sawyer(), loaded_scene, demos, errors, builtin_demos=builtin)
