"""Objective demonstration quality (thesis §3.3.5.1): style consistency and robot feasibility.

* **Mean warping distance.** The demonstrations' tool positions are summarised by a Gaussian
  mixture regression (GMR) mean trajectory: a :class:`sklearn.mixture.GaussianMixture` fitted on
  (normalised time, x, y, z) of every frame, conditioned on time. Each demonstration is then
  compared with that mean by dynamic time warping (``dtaidistance.dtw_ndim``, Euclidean); the
  mean and variance of those distances say how consistently a user demonstrated.
* **Robot-feasibility %.** The share of demonstrations whose every frame is inside the joint
  limits, collision-free in the scene and under the joint speed limits — what a tong demo with
  no assist may fail, while kinesthetic demos pass by construction.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.special import logsumexp

from arc_editor.demos.model import Demonstration

if TYPE_CHECKING:
    from arc_editor.robot import Sawyer
    from arc_editor.scene import Scene

DEFAULT_COMPONENTS = 16
"""Enough for a smooth 10 s demo to come back within 1 mm from GMR of copies of itself."""
DEFAULT_POINTS = 200
MAX_FIT_FRAMES = 4000
"""Frames per fit (evenly subsampled over all demos): GMM fitting time stays bounded."""


def normalised_time(demo: Demonstration) -> NDArray[np.float64]:
    """Frame times mapped to [0, 1], so demos of different speed share one time axis."""
    span = demo.times[-1] - demo.times[0]
    if span <= 0:
        return np.linspace(0.0, 1.0, demo.n_frames)
    return (demo.times - demo.times[0]) / span


def _check_demos(demos: Sequence[Demonstration]) -> None:
    if not demos:
        raise ValueError("demonstration quality needs at least one demonstration")
    for demo in demos:
        if demo.n_frames < 2:
            raise ValueError(f"demonstration {demo.name!r} has {demo.n_frames} frame(s), need ≥ 2")


def gmr_mean_trajectory(
    demos: Sequence[Demonstration],
    n_components: int = DEFAULT_COMPONENTS,
    n_points: int = DEFAULT_POINTS,
    *,
    seed: int = 0,
) -> NDArray[np.float64]:
    """GMR mean tool position (n_points, 3) at evenly spaced normalised times in [0, 1].

    With mixture weights π_k, means μ_k = (μ_t, μ_x) and covariances Σ_k, the conditional mean
    is Σ_k h_k(t) (μ_x + Σ_xt Σ_tt⁻¹ (t − μ_t)), h_k(t) ∝ π_k N(t; μ_t, Σ_tt).
    """
    from sklearn.mixture import GaussianMixture

    _check_demos(demos)
    data = np.concatenate([np.c_[normalised_time(d), d.positions] for d in demos])
    if len(data) > MAX_FIT_FRAMES:
        data = data[np.linspace(0, len(data) - 1, MAX_FIT_FRAMES).round().astype(int)]
    components = max(1, min(n_components, len(np.unique(data, axis=0))))
    gmm = GaussianMixture(
        n_components=components, covariance_type="full", reg_covar=1e-8, random_state=seed
    )
    gmm.fit(data)
    return gmr(gmm.weights_, gmm.means_, gmm.covariances_, np.linspace(0.0, 1.0, n_points))


def gmr(
    weights: ArrayLike, means: ArrayLike, covariances: ArrayLike, t: ArrayLike
) -> NDArray[np.float64]:
    """E[x | t] of a mixture over (t, x…): weights (K,), means (K, D+1), covs (K, D+1, D+1)."""
    weights = np.asarray(weights, dtype=float)
    means = np.asarray(means, dtype=float)
    cov = np.asarray(covariances, dtype=float)
    t = np.asarray(t, dtype=float)
    var_t = cov[:, 0, 0]  # (K,)
    diff = t[:, None] - means[None, :, 0]  # (M, K)
    log_h = np.log(weights) - 0.5 * (np.log(2.0 * np.pi * var_t) + diff**2 / var_t)
    h = np.exp(log_h - logsumexp(log_h, axis=1, keepdims=True))  # responsibilities (M, K)
    slope = cov[:, 1:, 0] / var_t[:, None]  # Σ_xt Σ_tt⁻¹, (K, D)
    cond = means[None, :, 1:] + diff[:, :, None] * slope[None]  # (M, K, D)
    return np.einsum("mk,mkd->md", h, cond)


def _resample(demo: Demonstration, n_points: int) -> NDArray[np.float64]:
    """Tool positions at ``n_points`` even normalised times: the recording rate drops out."""
    t = normalised_time(demo)
    grid = np.linspace(0.0, 1.0, n_points)
    keep = np.r_[True, np.diff(t) > 0]  # np.interp needs increasing abscissae
    return np.stack([np.interp(grid, t[keep], demo.positions[keep, i]) for i in range(3)], axis=1)


def warping_distances(demos: Sequence[Demonstration], mean: ArrayLike) -> dict[str, Any]:
    """DTW distance (m) of each demo to ``mean`` (M, 3), in order, and their mean and variance.

    Each demo is resampled to M points first, so a 100 Hz recording is not penalised against a
    20 Hz one; the distance is dtaidistance's: the square root of the summed squared Euclidean
    point distances along the optimal warping path.
    """
    from dtaidistance import dtw_ndim

    _check_demos(demos)
    reference = np.ascontiguousarray(np.asarray(mean, dtype=np.double))
    if reference.ndim != 2 or reference.shape[1] != 3 or len(reference) < 2:
        raise ValueError(f"mean trajectory must be (M ≥ 2, 3), got {reference.shape}")
    distances = np.array(
        [
            dtw_ndim.distance(np.ascontiguousarray(_resample(d, len(reference))), reference)
            for d in demos
        ]
    )
    return {
        "per_demo": [float(v) for v in distances],
        "mean": float(distances.mean()),
        "variance": float(distances.var()),
    }


def _first(mask: NDArray[np.bool_]) -> int | None:
    return int(np.argmax(mask)) if mask.any() else None


def demo_feasibility(
    demo: Demonstration, robot: Sawyer, scene: Scene | None = None, *, speed_scale: float = 1.0
) -> dict[str, Any]:
    """Which frames of ``demo`` the robot could not execute, per check.

    ``joint_limits``: frames outside the position limits. ``collision``: frames penetrating the
    scene or the robot itself, or reached by a straight motion from the previous frame that
    certification finds colliding (exact FCL geometry; ``None`` when no scene is given).
    ``velocity``: steps whose finite-difference joint speed exceeds ``speed_scale`` × the URDF
    limit (a step of zero duration that moves counts as infinitely fast; repeated identical
    frames do not).
    """
    limits = robot.joint_limits
    outside = ~limits.contains(demo.q)
    checks: dict[str, Any] = {
        "joint_limits": {
            "ok": not outside.any(),
            "frames": int(outside.sum()),
            "first_frame": _first(outside),
        }
    }
    if scene is None:
        checks["collision"] = None
    else:
        from arc_editor.robot import CollisionWorld  # lazily, as demos.io: reading loads no MuJoCo

        world = CollisionWorld.for_scene(robot, scene)
        hits = np.asarray(world.in_collision(demo.q), dtype=bool).copy()
        if demo.n_frames > 1:
            hits[1:] |= np.array([not v.free for v in world.path_verdicts(demo.q)], dtype=bool)
        checks["collision"] = {
            "ok": not hits.any(),
            "frames": int(hits.sum()),
            "first_frame": _first(hits),
        }
    dq = np.abs(np.diff(demo.q, axis=0))
    dt = np.diff(demo.times)
    moved = dq.max(axis=1) > 0 if len(dq) else np.zeros(0, dtype=bool)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(dt[:, None] > 0, dq / np.where(dt > 0, dt, 1.0)[:, None], np.inf)
    ratio = np.where(moved[:, None], ratio, 0.0) / (speed_scale * limits.velocity)
    worst = ratio.max(axis=1) if len(ratio) else np.zeros(0)
    fast = worst > 1.0
    checks["velocity"] = {
        "ok": not fast.any(),
        "steps": int(fast.sum()),
        "first_frame": None if not fast.any() else int(np.argmax(fast)) + 1,
        "max_ratio": float(worst.max()) if len(worst) else 0.0,
    }
    failed = [name for name, check in checks.items() if check is not None and not check["ok"]]
    return {"name": demo.name, "feasible": not failed, "failed": failed, "checks": checks}


def feasibility(
    demos: Sequence[Demonstration], robot: Sawyer, scene: Scene | None = None
) -> dict[str, Any]:
    """Robot-feasibility %: demos passing every check, with each demo's failing checks."""
    _check_demos(demos)
    per_demo = [demo_feasibility(d, robot, scene) for d in demos]
    passed = sum(r["feasible"] for r in per_demo)
    return {
        "percent": 100.0 * passed / len(per_demo),
        "feasible": passed,
        "total": len(per_demo),
        "collision_checked": scene is not None,
        "per_demo": per_demo,
    }


def quality_report(
    demos: Sequence[Demonstration],
    robot: Sawyer,
    scene: Scene | None = None,
    *,
    n_components: int = DEFAULT_COMPONENTS,
    n_points: int = DEFAULT_POINTS,
) -> dict[str, Any]:
    """Everything ``arc-editor inspect --quality`` reports, JSON-ready."""
    mean = gmr_mean_trajectory(demos, n_components=n_components, n_points=n_points)
    return {
        "demos": [d.name for d in demos],
        "scene": None if scene is None else scene.name,
        "gmr": {"n_components": n_components, "n_points": n_points},
        "warping_distance": warping_distances(demos, mean),
        "feasibility": feasibility(demos, robot, scene),
    }


def format_quality(report: dict[str, Any]) -> str:
    """The quality report as a few readable lines."""
    warp = report["warping_distance"]
    feas = report["feasibility"]
    scene = report["scene"] or "none (collisions not checked)"
    lines = [
        f"demonstration quality of {len(report['demos'])} demos (scene: {scene})",
        f"  DTW distance to the GMR mean ({report['gmr']['n_components']} components, "
        f"{report['gmr']['n_points']} points): mean {warp['mean']:.4f} m, "
        f"variance {warp['variance']:.6f} m²",
        f"  robot-feasible: {feas['feasible']}/{feas['total']} ({feas['percent']:.1f} %)",
    ]
    for entry, distance in zip(feas["per_demo"], warp["per_demo"], strict=True):
        status = "ok" if entry["feasible"] else "FAILS " + ", ".join(entry["failed"])
        checks = entry["checks"]
        details = []
        if not checks["joint_limits"]["ok"]:
            details.append(f"{checks['joint_limits']['frames']} frames outside joint limits")
        if checks["collision"] is not None and not checks["collision"]["ok"]:
            details.append(f"{checks['collision']['frames']} frames in collision")
        if not checks["velocity"]["ok"]:
            details.append(
                f"{checks['velocity']['steps']} steps too fast "
                f"(max {checks['velocity']['max_ratio']:.2f}× the limit)"
            )
        extra = f" ({'; '.join(details)})" if details else ""
        lines.append(f"    {entry['name']}: DTW {distance:.4f} m, {status}{extra}")
    return "\n".join(lines)
