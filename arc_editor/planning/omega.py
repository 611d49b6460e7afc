"""Intersection points for IPD-Relaxation: Omega Optimization (OO), constraint-only (CO),
keyframe-only (KF) and keyframe samples resampled until near the constraints (KF+resample).

Omega Optimization (thesis Alg. 5, Eq. 4.6) minimises, from a keyframe candidate
:math:`q_{kf}`,

.. math::

    f(q) = w_c \\sum_j GL\\big(e_j(q)\\big)
         + w_p\\, GL\\big(d_p(q, q_{kf}) / s_p\\big) + w_r\\, GL\\big(d_r(q, q_{kf}) / s_r\\big),

where :math:`e_j = \\max(r_j + m, 0)` is the excess of each term of the union of the current and
upcoming constraints (their own residual forms, not hand-written TSRs), :math:`d_p, d_r` the
task-space position and orientation distances to the candidate (scaled by :math:`s_p, s_r`),
and the *groove loss* of RelaxedIK (Rakita et al.)

.. math::

    GL(x) = -\\exp\\!\\big(-x^2 / (2c^2)\\big) + a x^2,

steep near zero and quadratic far away, so several terms can be summed without one swamping
the rest. L-BFGS-B (scipy) minimises it inside the configuration bounds with analytic
gradients. CO is the same program with :math:`w_p = w_r = 0` from a uniform seed. Every
optimised point then passes the *omega test*
(:func:`~arc_editor.planning.projection.project_nearby`): it must project onto the combined
constraints within ``omega_tolerance`` (thesis: 0.075) and be collision-free; the projection
(strictly on the constraints) is the intersection point. OO and CO draw again, up to
``max_attempts`` times, while the test fails (Alg. 4's ``while !valid`` loop).

KF is the thesis's *Keyframe-Only* condition (§4.3.4 (2): "utilize points directly sampled from
the constraint transition keyframe distributions as the intersection points"; §4.2.5: "some
evaluation conditions directly use this sampled point without optimization"): **one** draw of
the keyframe's distribution (clipped into the joint limits) is the intersection point, whether
or not it satisfies the combined constraints — nothing is resampled, optimised or projected.
Off the constraints it is reported ``on_manifold=False``, and the segment planner must start and
end at it: it admits such an end state only when its projection onto the segment's constraints
lies within the relaxed tolerance (§4.3.4: "injected into the tree with a relaxed ε tolerance";
:mod:`arc_editor.planning.constrained`) and bridges it there, counted off the manifold in A2F;
a sample farther off fails that segment. That is why KF mostly fails in Domain III (thesis
0.8–11.2 %, Table 4.3: one sample too far off or in collision, of the pouring skill's six
transitions, sinks the plan) yet succeeds in the simpler Domain II (thesis 100 %, Table 4.2).
The only early verdict is a sample in collision, which no segment could start or end at either.

KF+resample (ours, not a thesis condition) keeps drawing, up to ``max_attempts`` times, until a
sample is collision-free and within the relaxed tolerance of the combined constraints, and takes
that sample as it is: it hides most of what makes keyframe-only points fail, so it succeeds far
more often than the thesis's KF; ``bench ipd`` shows both rows.

A cancel token is checked before every attempt and every objective evaluation: the
:class:`~arc_editor.errors.PlanningCancelled` it raises inside L-BFGS-B leaves ``minimize``
unchanged (scipy does not catch it), so a long optimisation stops at its next evaluation.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import minimize

from arc_editor.errors import PlanningError
from arc_editor.planning.cancel import CancelToken, token_or_never
from arc_editor.planning.projection import project_nearby
from arc_editor.planning.space import PlanningSpace

METHODS = ("kf", "kf+resample", "co", "oo")
"""Every intersection-point method, in the order of the thesis's tables (KF, CO, OO)."""
METHOD_LABELS = {"kf": "KF", "kf+resample": "KF+resample", "co": "CO", "oo": "OO"}
"""How reports, ``bench ipd`` conditions and the editor's Method dropdown name each method."""
GROOVE_WIDTH = 0.1
GROOVE_SLOPE = 10.0


class IntersectionPoint(NamedTuple):
    """A point for a constraint transition, how it was found, or why none was."""

    valid: bool
    q: NDArray[np.float64]
    attempts: int
    on_manifold: bool
    """Whether ``q`` satisfies the combined constraints (KF points may not)."""
    reason: str


def groove_loss(x: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Groove loss and its derivative, elementwise."""
    gauss = np.exp(-(x**2) / (2.0 * GROOVE_WIDTH**2))
    return -gauss + GROOVE_SLOPE * x**2, gauss * x / GROOVE_WIDTH**2 + 2.0 * GROOVE_SLOPE * x


class OmegaWeights(NamedTuple):
    """Weights of Eq. 4.6 (constraint excess, candidate position, candidate orientation).

    The constraint weight is large: a weighted sum leaves a residual violation inversely
    proportional to it, and the result must pass the omega test's tolerance (with 10, a third of
    participant 2's transition points missed it; with 1000, none did).
    """

    constraint: float = 1000.0
    position: float = 1.0
    orientation: float = 1.0


DEFAULT_WEIGHTS = OmegaWeights()


def omega_objective(
    space: PlanningSpace,
    ids: frozenset[str],
    candidate: NDArray[np.float64] | None,
    *,
    weights: OmegaWeights,
    margin: float,
    scale: tuple[float, float],
):
    """``f(q) -> (value, gradient)`` of Eq. 4.6 (no candidate terms when ``candidate`` is None)."""

    def objective(q: NDArray[np.float64]) -> tuple[float, NDArray[np.float64]]:
        values, jacobian = space.terms(ids, q)
        excess = np.maximum(values + margin, 0.0)
        loss, slope = groove_loss(excess)
        total = weights.constraint * float(np.sum(loss + 1.0))
        gradient = weights.constraint * ((slope * (excess > 0)) @ jacobian)
        if candidate is not None and (weights.position or weights.orientation):
            distance = space.candidate_distance(q, candidate)
            scaled = distance.value / np.asarray(scale)
            loss, slope = groove_loss(scaled)
            w = np.array([weights.position, weights.orientation])
            total += float(np.sum(w * (loss + 1.0)))
            gradient = gradient + (w * slope / np.asarray(scale)) @ distance.gradient
        return total, gradient

    return objective


def omega_optimize(
    space: PlanningSpace,
    ids: frozenset[str],
    seed: NDArray[np.float64],
    *,
    use_candidate: bool,
    weights: OmegaWeights = DEFAULT_WEIGHTS,
    margin: float = 2e-3,
    max_iterations: int = 200,
    cancel: CancelToken | None = None,
) -> NDArray[np.float64]:
    """Minimise Eq. 4.6 from ``seed`` (the candidate itself when ``use_candidate``).

    Raises:
        PlanningCancelled: ``cancel`` was cancelled (checked at every objective evaluation).
    """
    token = token_or_never(cancel)
    scale = tuple(getattr(space, "candidate_scale", (1.0, 1.0)))
    objective = omega_objective(
        space,
        ids,
        seed.copy() if use_candidate else None,
        weights=weights,
        margin=margin,
        scale=scale,  # type: ignore[arg-type]
    )

    def checked(q: NDArray[np.float64]) -> tuple[float, NDArray[np.float64]]:
        token.check()
        return objective(q)

    result = minimize(
        checked,
        np.clip(seed, space.lower, space.upper),
        jac=True,
        method="L-BFGS-B",
        bounds=list(zip(space.lower, space.upper, strict=True)),
        options={"maxiter": max_iterations},
    )
    return np.asarray(result.x, dtype=float)


def intersection_point(
    space: PlanningSpace,
    ids: Iterable[str],
    draw_candidate,
    *,
    method: str,
    rng: np.random.Generator,
    omega_tolerance: float,
    relaxed_distance: float,
    max_attempts: int = 20,
    margin: float = 2e-3,
    weights: OmegaWeights = DEFAULT_WEIGHTS,
    cancel: CancelToken | None = None,
) -> IntersectionPoint:
    """Alg. 4 lines 4–11 for one transition keyframe: draw, accept or optimise, test, repeat.

    ``draw_candidate(rng)`` samples the keyframe's distribution. A candidate that already
    satisfies the combined constraints (and is free) is taken as it is, for every method but
    CO. KF draws once and never repeats (module doc).

    Raises:
        PlanningCancelled: ``cancel`` was cancelled (checked before every attempt, in the
            optimiser and in the projections).
    """
    if method not in METHODS:
        raise PlanningError(f"method must be one of {METHODS}, got {method!r}")
    token = token_or_never(cancel)
    ids = frozenset(ids)
    last = ""
    for attempt in range(1, max_attempts + 1):
        token.check()
        candidate = np.clip(np.asarray(draw_candidate(rng), dtype=float), space.lower, space.upper)
        free = not bool(space.collides(candidate[None])[0])
        holds = free and bool(space.holds(ids, candidate)[0])
        if holds and method != "co":
            return IntersectionPoint(True, candidate, attempt, True, "")
        if method == "kf":  # its one draw, as it is: never a second attempt (module doc)
            if not free:
                reason = "the keyframe sample is in collision (KF takes its one sample as it is)"
                return IntersectionPoint(False, candidate, attempt, False, reason)
            return IntersectionPoint(True, candidate, attempt, False, "")
        if method == "kf+resample":
            near = project_nearby(
                space,
                ids,
                candidate,
                tolerance=relaxed_distance,
                margin=margin,
                tolerance_name="relaxed tolerance",
                cancel=token,
            )
            if near.ok and free:
                return IntersectionPoint(True, candidate, attempt, False, "")
            last = near.reason or "is in collision"
            continue
        seed = candidate if method == "oo" else rng.uniform(space.lower, space.upper)
        optimised = omega_optimize(
            space,
            ids,
            seed,
            use_candidate=method == "oo",
            weights=weights,
            margin=margin,
            cancel=token,
        )
        near = project_nearby(
            space,
            ids,
            optimised,
            tolerance=omega_tolerance,
            margin=margin,
            tolerance_name="omega tolerance",
            cancel=token,
        )
        if near.ok:
            return IntersectionPoint(True, near.q, attempt, True, "")
        last = near.reason
    return IntersectionPoint(
        False,
        np.zeros(space.dof),
        max_attempts,
        False,
        f"no valid intersection point in {max_attempts} attempts (last: {last})",
    )
