"""Domain I sampling: valid configurations from uniform and demonstration-biased seeds."""

from __future__ import annotations

import numpy as np
import pytest

from arc_editor.constraints import ConstraintSet
from arc_editor.demos import find_demo_files, load_demonstration
from arc_editor.lfd.keyframe_model import fit_kde
from arc_editor.paths import CONSTRAINTS_DIR
from arc_editor.planning.sampling import sample_satisfying
from arc_editor.robot import Sawyer
from arc_editor.workspace import builtin_demo_dir


def test_biased_seeds_need_fewer_projection_iterations(robot: Sawyer) -> None:
    upright = ConstraintSet.load(CONSTRAINTS_DIR / "pouring_builtin.json")["upright"]
    demos = [load_demonstration(p) for p in find_demo_files(builtin_demo_dir("pouring"))]
    points = np.vstack(
        [d.q[[i for i, ids in enumerate(d.applied) if "upright" in ids]] for d in demos]
    )
    kde = fit_kde(points, 0.05)
    uniform = sample_satisfying(robot, [upright], 40, seed=0)
    biased = sample_satisfying(robot, [upright], 40, kde=kde, biased=1.0, seed=0)
    for run in (uniform, biased):
        assert len(run.configurations) == 40
        positions, quats = robot.fk_pose(run.configurations)
        assert upright.test(positions, quats).all()
        assert robot.joint_limits.contains(run.configurations).all()
    assert biased.projection_iterations < uniform.projection_iterations
    with pytest.raises(ValueError, match="needs a keyframe KDE"):
        sample_satisfying(robot, [upright], 1, biased=0.5)
