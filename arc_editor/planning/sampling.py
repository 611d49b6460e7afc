"""Constraint-satisfying configurations from mixed seeds (thesis Domain I, Fig. 4.12).

A seed is drawn either uniformly within the joint limits or, with probability ``biased``, from a
demonstration keyframe's KDE; it is then projected onto the constraint set
(:func:`arc_editor.planning.projection.project`, which accepts a point only where the
constraints' own tests hold and keeps it
:data:`~arc_editor.planning.projection.PROJECTION_MARGIN` inside their bounds, so the verdict
does not hang on rounding). Seeds near the demonstrations start close to the manifold, so
biased sampling needs fewer and shorter projections; keeping a uniform fraction preserves
probabilistic completeness for the planner that uses these samples.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray
from sklearn.neighbors import KernelDensity

from arc_editor.constraints.base import Constraint
from arc_editor.planning.projection import project
from arc_editor.robot import Sawyer


class SamplingRun(NamedTuple):
    """``count`` valid configurations and what it took to get them."""

    configurations: NDArray[np.float64]
    attempts: int
    seconds: float
    projection_iterations: int


def sample_satisfying(
    robot: Sawyer,
    constraints: Sequence[Constraint],
    count: int,
    *,
    kde: KernelDensity | None = None,
    biased: float = 0.0,
    seed: int = 0,
    max_attempts: int | None = None,
) -> SamplingRun:
    """Draw seeds (a ``biased`` fraction from ``kde``) and project them until ``count`` succeed."""
    if not 0.0 <= biased <= 1.0:
        raise ValueError(f"biased must be a fraction in [0, 1], got {biased}")
    if biased > 0.0 and kde is None:
        raise ValueError("biased sampling needs a keyframe KDE")
    rng = np.random.default_rng(seed)
    limits = robot.joint_limits
    found: list[NDArray[np.float64]] = []
    attempts = iterations = 0
    limit = max_attempts if max_attempts is not None else 50 * count
    start = time.perf_counter()
    while len(found) < count and attempts < limit:
        attempts += 1
        if kde is not None and rng.uniform() < biased:
            q0 = kde.sample(1, random_state=int(rng.integers(2**31)))[0]
        else:
            q0 = rng.uniform(limits.lower, limits.upper)
        result = project(robot, constraints, q0, max_iterations=50)
        iterations += result.iterations
        if result.converged:
            found.append(result.q)
    return SamplingRun(
        np.array(found).reshape(-1, robot.dof), attempts, time.perf_counter() - start, iterations
    )
