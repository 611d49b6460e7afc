"""A real skill file that is quick to learn, for command tests that need one."""

from __future__ import annotations

from pathlib import Path


def save_tiny_skill(path: Path) -> Path:
    """Learn from two built-in pouring demos with few samples (well under a second) and save."""
    from arc_editor.constraints import ConstraintSet
    from arc_editor.demos import find_demo_files, load_demonstrations
    from arc_editor.lfd import LearningParameters, build_skill, save_skill
    from arc_editor.paths import CONSTRAINTS_DIR
    from arc_editor.robot import Sawyer
    from arc_editor.workspace import builtin_demo_dir

    demos, errors = load_demonstrations(find_demo_files(builtin_demo_dir("pouring"))[:2])
    assert not errors
    params = LearningParameters(relearn_samples=20, culling_samples=5, reconstruction_samples=5)
    constraints = ConstraintSet.load(CONSTRAINTS_DIR / "pouring_builtin.json")
    skill = build_skill(demos, constraints, robot=Sawyer(), params=params, scene_name="pouring")
    return save_skill(skill, path)
