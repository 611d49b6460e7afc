"""A real skill that is quick to learn, for tests that need one (well under a second)."""

from __future__ import annotations

from pathlib import Path
from typing import Any


def small_skill(robot: Any = None, *, seed: int = 0) -> Any:
    """Learnt from two built-in pouring demos with few samples."""
    from arc_editor.constraints import ConstraintSet
    from arc_editor.demos import find_demo_files, load_demonstrations
    from arc_editor.lfd import LearningParameters, build_skill
    from arc_editor.paths import CONSTRAINTS_DIR
    from arc_editor.robot import Sawyer
    from arc_editor.workspace import builtin_demo_dir

    demos, errors = load_demonstrations(find_demo_files(builtin_demo_dir("pouring"))[:2])
    assert not errors
    params = LearningParameters(relearn_samples=20, culling_samples=5, reconstruction_samples=5)
    constraints = ConstraintSet.load(CONSTRAINTS_DIR / "pouring_builtin.json")
    return build_skill(
        demos,
        constraints,
        robot=robot or Sawyer(),
        params=params,
        seed=seed,
        scene_name="pouring",
    )


def save_tiny_skill(path: Path) -> Path:
    """:func:`small_skill`, saved."""
    from arc_editor.lfd import save_skill

    return save_skill(small_skill(), path)
