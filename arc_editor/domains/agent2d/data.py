"""Domain II demonstrations → the planning problem: loading, downsampling, alignment into
keyframes with one KDE each, bandwidth scoring, and the gold demonstration for A2S."""

from __future__ import annotations

import time
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from arc_editor.demos.cairo import load_2d_demonstration
from arc_editor.demos.io import find_demo_files
from arc_editor.domains.agent2d.constraints import wrap_heading
from arc_editor.domains.agent2d.space import AgentSpace
from arc_editor.errors import DemonstrationError, LfdError, PlanningError
from arc_editor.lfd.alignment import DEFAULT_REFERENCE, Alignment, align_demonstrations
from arc_editor.lfd.keyframe_model import fit_kde, held_out_log_likelihood
from arc_editor.lfd.keyframes import BOUNDARY, KeyframeSpec, keyframe_points, segment_keyframes
from arc_editor.planning.space import PlanningKeyframe, PlanningProblem

BANDWIDTH_PX = 7.0
"""Default KDE bandwidth (isotropic in px and degrees).

The thesis's 0.15 (and the lab code's 0.35) are far below one pixel: the KDE would be the
empirical distribution. 7 is chosen by leave-one-demonstration-out log-likelihood on the real
data (:func:`held_out_bandwidth_scores`, mean over every keyframe, fit on two demonstrations and
scored on the third): the optimum is 10 px for participant 1 and 5 px for participants 2 and 3,
and 7 px is within 0.5 nat of each participant's optimum. It matches the spread of the
demonstrations inside a keyframe window (per-axis standard deviations of 2–9 px at the
transition keyframes) and stays well inside ε = 50 px.
"""

_START = np.array([100.0, 500.0, 360.0])
_START.flags.writeable = False
_GOAL = np.array([1205.0, 500.0, 360.0])
_GOAL.flags.writeable = False
START: NDArray[np.float64] = _START
"""The lab's start state (x px, y px, θ deg)."""
GOAL: NDArray[np.float64] = _GOAL
"""The lab's goal state (x px, y px, θ deg), at the lower end of c3."""


class AgentDemo(NamedTuple):
    """A downsampled Domain II demonstration as the aligner sees it (duck-typed on ``q``,
    ``applied``, ``name``): states (M, 3) with θ in the chart, their annotations and the
    original frame index of each kept state."""

    name: str
    q: NDArray[np.float64]
    applied: list[frozenset[str]]
    frames: NDArray[np.int64]
    source: str


def downsample_indices(
    q: NDArray[np.float64], applied: Sequence[frozenset[str]], stride: int = 1
) -> NDArray[np.int64]:
    """Frames kept from a recording: repeats dropped, then every ``stride``-th state.

    A frame is a repeat when both its state and its annotation equal the frame before it (the
    agent at rest: 65–86 % of the real demonstrations' frames). Of the remaining frames every
    ``stride``-th is kept, together with every frame whose annotation differs from the frame
    before it (so no constraint transition moves) and the last distinct state (the trailing
    repeats of the final rest are dropped like any other).
    """
    if isinstance(stride, bool) or not isinstance(stride, int) or stride < 1:
        raise PlanningError(f"stride must be an integer of at least 1, got {stride!r}")
    n = len(q)
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    changed = np.ones(n, dtype=bool)
    changed[1:] = np.any(q[1:] != q[:-1], axis=1)
    annotation_change = np.zeros(n, dtype=bool)
    annotation_change[1:] = [a != b for a, b in zip(applied[1:], applied[:-1], strict=True)]
    distinct = np.flatnonzero(changed | annotation_change)
    keep = np.zeros(len(distinct), dtype=bool)
    keep[::stride] = True
    keep |= annotation_change[distinct]
    keep[-1] = True
    return distinct[keep].astype(np.int64)


class Domain2Data(NamedTuple):
    """The demonstrations of one participant, aligned and segmented into keyframes."""

    directory: Path
    demos: list[AgentDemo]
    alignment: Alignment
    specs: list[KeyframeSpec]
    raw_frames: list[int]
    """Frame count of each recording before downsampling."""
    timings: dict[str, float]
    """Seconds spent reading, aligning (``"load"``, ``"align"``)."""


def _demo_files(participant_dir: Path) -> list[Path]:
    input_dir = participant_dir / "input"
    if not input_dir.is_dir():
        raise DemonstrationError(
            input_dir,
            "",
            "a directory of cairo_2d_sim demonstrations (participant_dir/input/*.json.gz): "
            "it does not exist",
        )
    files = find_demo_files(input_dir)
    if not files:
        raise DemonstrationError(
            input_dir, "", "at least one cairo_2d_sim demonstration (*.json.gz): found none"
        )
    return files


def prepare_domain2(
    participant_dir: str | Path,
    *,
    window: int = 10,
    interval: int = 20,
    stride: int = 1,
    reference: str | int = DEFAULT_REFERENCE,
    inherit: str = "segment",
    files: Sequence[Path] | None = None,
) -> Domain2Data:
    """Read ``participant_dir/input/*`` (natural order; or ``files``, e.g. the ones a data
    layout kept), downsample, align (DTW on (x, y, θ)), merge the annotations and segment
    keyframes with the both-sides boundary rule.

    DTW compares states with the Euclidean distance in (px, px, deg). Dropping the repeated
    states (:func:`downsample_indices`) cuts the real recordings from 3000–7000 frames to
    ~950–1050, and alignment from 2–7 s to 0.05–0.2 s with the same keyframe sequence.
    """
    directory = Path(participant_dir)
    files = list(files) if files is not None else _demo_files(directory)
    started = time.perf_counter()
    demos: list[AgentDemo] = []
    raw_frames: list[int] = []
    for path in files:
        recording = load_2d_demonstration(path)
        q = recording.q
        kept = downsample_indices(q, recording.applied, stride)
        states = q[kept].copy()
        states[:, 2] = wrap_heading(states[:, 2])
        demos.append(
            AgentDemo(
                name=recording.name,
                q=states,
                applied=[recording.applied[i] for i in kept.tolist()],
                frames=kept,
                source=str(path),
            )
        )
        raw_frames.append(recording.n_frames)
    loaded = time.perf_counter()
    try:
        alignment = align_demonstrations(demos, reference=reference)  # type: ignore[arg-type]
        specs = segment_keyframes(
            alignment.applied,
            window=window,
            interval=interval,
            boundary_rule="both",
            inherit=inherit,
        )
    except LfdError as exc:
        raise PlanningError(f"{directory}: cannot build the keyframe model: {exc}") from exc
    aligned = time.perf_counter()
    return Domain2Data(
        directory=directory,
        demos=demos,
        alignment=alignment,
        specs=specs,
        raw_frames=raw_frames,
        timings={"load": loaded - started, "align": aligned - loaded},
    )


def _points(data: Domain2Data, spec: KeyframeSpec, which: Sequence[int] | None = None):
    chosen = range(len(data.demos)) if which is None else which
    demos = [data.demos[k] for k in chosen]
    alignment = data.alignment._replace(indices=tuple(data.alignment.indices[k] for k in chosen))
    points = keyframe_points(demos, alignment, spec)  # type: ignore[arg-type]
    return points.reshape(-1, 3)  # (0, 7) when there are no blocks


def load_domain2_problem(
    participant_dir: str | Path,
    *,
    bandwidth: float = BANDWIDTH_PX,
    window: int = 10,
    interval: int = 20,
    stride: int = 1,
    reference: str | int = DEFAULT_REFERENCE,
    inherit: str = "segment",
    space: AgentSpace | None = None,
    files: Sequence[Path] | None = None,
) -> PlanningProblem:
    """The Domain II planning problem of one participant: the agent, the keyframes learnt from
    the demonstrations (one KDE of bandwidth ``bandwidth`` px/deg per keyframe, fit on the
    states of every demonstration in its window, repeats dropped) and the lab's start and goal.

    ``window``/``interval`` are in aligned steps of the downsampled demonstrations, and
    ``files`` replaces the ``input/`` listing (see :func:`prepare_domain2`).

    Raises:
        DemonstrationError: no ``input`` directory, no demonstrations in it, or a bad file.
        PlanningError: a bad parameter, or annotations that cannot be merged.
    """
    if not (isinstance(bandwidth, int | float) and bandwidth > 0):
        raise PlanningError(f"bandwidth must be a positive number, got {bandwidth!r}")
    data = prepare_domain2(
        participant_dir,
        window=window,
        interval=interval,
        stride=stride,
        reference=reference,
        inherit=inherit,
        files=files,
    )
    space = AgentSpace() if space is None else space
    unknown = set().union(*(spec.constraint_ids for spec in data.specs)) - space.constraint_ids()
    if unknown:
        raise PlanningError(
            f"{data.directory}: the demonstrations apply constraints {sorted(unknown)} that the "
            f"space does not define (known: {sorted(space.constraint_ids())})"
        )
    keyframes = []
    for spec in data.specs:
        points = _points(data, spec)
        if len(points) == 0:
            raise PlanningError(f"{data.directory}: keyframe {spec.index} has no points")
        keyframes.append(
            PlanningKeyframe(
                index=spec.index,
                boundary=spec.kind == BOUNDARY,
                constraint_ids=spec.constraint_ids,
                points=points,
                kde=fit_kde(points, float(bandwidth)),
            )
        )
    return PlanningProblem(
        space=space,
        keyframes=keyframes,
        start=START.copy(),
        goal=GOAL.copy(),
        name=f"domain2/{data.directory.name}",
    )


def held_out_bandwidth_scores(data: Domain2Data, bandwidths: Iterable[float]) -> dict[float, float]:
    """Leave-one-demonstration-out score of each KDE bandwidth, for choosing it from the data.

    For each keyframe, :func:`~arc_editor.lfd.keyframe_model.held_out_log_likelihood` of the
    demonstrations' window points (each demonstration scored under a KDE of the others); the
    score is the mean over keyframes (nats per point, higher is better). Needs at least two
    demonstrations.
    """
    n = len(data.demos)
    if n < 2:
        raise PlanningError(f"{data.directory}: held-out scoring needs at least 2 demonstrations")
    per_demo = [[_points(data, spec, [k]) for k in range(n)] for spec in data.specs]
    return {
        float(bandwidth): float(
            np.mean([held_out_log_likelihood(blocks, float(bandwidth)) for blocks in per_demo])
        )
        for bandwidth in bandwidths
    }


def load_gold(
    participant_dir: str | Path,
    *,
    drop_repeats: bool = False,
    files: Sequence[Path] | None = None,
) -> NDArray[np.float64]:
    """The task points (N, 2) px of the participant's gold demonstration (``gold/*``, or
    ``files``), for A2S.

    Exactly one gold file is expected. The frames are kept as recorded, repeats included (the
    lab's A2S used the whole recording); ``drop_repeats`` removes consecutive equal points.
    """
    gold_dir = Path(participant_dir) / "gold"
    if files is None:
        files = find_demo_files(gold_dir) if gold_dir.is_dir() else []
    if not files:
        raise DemonstrationError(
            gold_dir, "", "one cairo_2d_sim gold demonstration (*.json.gz): found none"
        )
    if len(files) > 1:
        raise PlanningError(
            f"{gold_dir}: expected one gold demonstration, found {len(files)}: "
            f"{', '.join(path.name for path in files)}"
        )
    xy = np.asarray(load_2d_demonstration(files[0]).xy, dtype=float).copy()
    if drop_repeats and len(xy) > 1:
        xy = xy[np.concatenate(([True], np.any(xy[1:] != xy[:-1], axis=1)))]
    return xy
