"""Import the constraints of a cairo-lfd ``config.json``, and check them against labelled demos.

Ids become the cairo numeric ids as strings (``"1"``, ``"2"`` …) so they match the demonstrations'
applied ids. cairo-lfd quaternions are (x, y, z, w) and are converted to (w, x, y, z). Mappings:

``HeightConstraint(reference_height, threshold_distance)``
    → :class:`HeightConstraint` above ``reference_height + threshold_distance`` along z, named
    ``above_table``. On ``cup_pour_repair`` (0.0 + 0.25) every frame labelled ``1`` of the
    constrained demo is at z ≥ 0.253 m (0 of 298 frames violate), and the label drops when z falls
    below 0.25.
``PlanarConstraint(reference_position, threshold_distance, direction, axis)``
    → :class:`HeightConstraint` along ``axis``: ``"positive"`` → above
    ``reference_position + threshold_distance``, ``"negative"`` → below
    ``reference_position − threshold_distance`` (the threshold treated as for
    ``HeightConstraint``; the only real config has threshold 0, so the sign convention of a
    non-zero threshold is not checked by data), named ``clearance``. ``ipd_pouring`` (z ≥ 0.15):
    0 of 2,121 labelled frames violate.
``OrientationConstraint(threshold_angle, axis)`` / ``UprightConstraint(threshold_angle, axis)``
    → :class:`OrientationConstraint` with the reference orientation
    ``robots[0].init_args.upright_pose.orientation`` (x, y, z, w), tool ``axis`` ("x"/"y"/"z"),
    ``max_angle_deg = threshold_angle``, free twist, named ``upright``. On ``cup_pour_repair`` the
    config says 5° while the recording behaved like ~20° (see :func:`label_consistency`): most
    labelled frames violate the 5° constraint. The threshold is imported unchanged — fixing it is
    an edit the user makes and sees.
``ConeConstraint(threshold_angle, reference_orientation)``
    → :class:`OrientationConstraint` around ``reference_orientation`` (x, y, z, w) with tool axis
    :data:`CONE_AXIS` = ``"x"``, named ``upright``. The config names no axis; over the nine
    ``ipd_pouring`` demonstrations the fraction of frames labelled ``1`` that pass our 15° test
    (recorded poses) is x: 3811/4197 = 90.8 %, y: 3674/4197 = 87.5 %, z: 3406/4197 = 81.2 %, so
    the lab's cone used the tool x axis (the same axis as its ``OrientationConstraint``).
``OverUnderConstraint(threshold_distance, reference_pose.position, axis)``
    → :class:`OverUnderConstraint` with ``center = reference_pose.position``, ``radius =
    threshold_distance``, the axis, no height bounds, named ``over_receptacle``
    (``above_item_id``/``below_item_id`` and the reference orientation are not geometric
    conditions and are dropped).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from arc_editor.constraints.base import Constraint
from arc_editor.constraints.constraint_set import ConstraintSet
from arc_editor.constraints.height import HeightConstraint
from arc_editor.constraints.orientation import OrientationConstraint
from arc_editor.constraints.over_under import OverUnderConstraint
from arc_editor.demos.model import Demonstration
from arc_editor.errors import ConstraintError
from arc_editor.fileio import read_json
from arc_editor.geometry import WXYZ_FROM_XYZW
from arc_editor.validation import describe, is_finite_number

CONE_AXIS = "x"
"""The tool axis of cairo-lfd's ``ConeConstraint`` (chosen from the data, see the docstring)."""

UPRIGHT_POSE_FIELD = "robots[0].init_args.upright_pose.orientation"


class _Reader:
    """Field access into one cairo constraint entry with errors naming the key path."""

    def __init__(self, path: Path | None, where: str, args: Mapping[str, Any]) -> None:
        self.path = path
        self.where = where
        self.args = args

    def get(self, key: str, expected: str) -> Any:
        if key not in self.args:
            raise ConstraintError(self.path, f"{self.where}.{key}", f"{expected} (missing)")
        return self.args[key]

    def number(self, key: str, expected: str) -> float:
        value = self.get(key, expected)
        if not is_finite_number(value):
            raise ConstraintError(
                self.path, f"{self.where}.{key}", f"{expected} (got {describe(value)})"
            )
        return float(value)

    def wrap(self, build: Callable[[], Constraint]) -> Constraint:
        try:
            return build()
        except ConstraintError as exc:
            raise ConstraintError(self.path, self.where, f"{exc.field}: {exc.expected}") from exc


def _xyzw_to_wxyz(value: Any, path: Path | None, field: str) -> tuple[float, ...]:
    if not isinstance(value, list | tuple) or len(value) != 4:
        raise ConstraintError(path, field, f"a quaternion [x, y, z, w] (got {describe(value)})")
    return tuple(value[i] for i in WXYZ_FROM_XYZW)  # raw: validated by the constraint


def _upright_orientation(payload: Mapping[str, Any], path: Path | None) -> tuple[float, ...]:
    try:
        orientation = payload["robots"][0]["init_args"]["upright_pose"]["orientation"]
    except (KeyError, IndexError, TypeError) as exc:
        raise ConstraintError(
            path, UPRIGHT_POSE_FIELD, "the upright pose an OrientationConstraint refers to"
        ) from exc
    return _xyzw_to_wxyz(orientation, path, UPRIGHT_POSE_FIELD)


def _convert(
    cls_name: str, cid: str, read: _Reader, payload: Mapping[str, Any], path: Path | None
) -> Constraint:
    if cls_name == "HeightConstraint":
        ref = read.number("reference_height", "the reference height (m)")
        threshold = read.number("threshold_distance", "the threshold distance (m)")
        return read.wrap(
            lambda: HeightConstraint(
                id=cid, name="above_table", reference_height=ref + threshold, direction="above"
            )
        )
    if cls_name == "PlanarConstraint":
        ref = read.number("reference_position", "the plane position along the axis (m)")
        threshold = read.number("threshold_distance", "the threshold distance (m)")
        direction = read.get("direction", '"positive" or "negative"')
        if direction not in ("positive", "negative"):
            raise ConstraintError(
                path,
                f"{read.where}.direction",
                f'"positive" or "negative" (got {describe(direction)})',
            )
        axis = read.args.get("axis", "z")
        above = direction == "positive"
        return read.wrap(
            lambda: HeightConstraint(
                id=cid,
                name="clearance",
                reference_height=ref + threshold if above else ref - threshold,
                direction="above" if above else "below",
                axis=axis,
            )
        )
    if cls_name in ("OrientationConstraint", "UprightConstraint"):
        angle = read.get("threshold_angle", "the threshold angle (degrees)")
        axis = read.get("axis", '"x", "y" or "z"')
        reference = _upright_orientation(payload, path)
        return read.wrap(
            lambda: OrientationConstraint(
                id=cid,
                name="upright",
                reference_quaternion_wxyz=reference,
                axis=axis,
                max_angle_deg=angle,
            )
        )
    if cls_name == "ConeConstraint":
        angle = read.get("threshold_angle", "the threshold angle (degrees)")
        reference = _xyzw_to_wxyz(
            read.get("reference_orientation", "a quaternion [x, y, z, w]"),
            path,
            f"{read.where}.reference_orientation",
        )
        return read.wrap(
            lambda: OrientationConstraint(
                id=cid,
                name="upright",
                reference_quaternion_wxyz=reference,
                axis=CONE_AXIS,
                max_angle_deg=angle,
            )
        )
    if cls_name == "OverUnderConstraint":
        radius = read.get("threshold_distance", "the radius (m)")
        pose = read.get("reference_pose", "the reference pose with a position")
        if not isinstance(pose, Mapping) or "position" not in pose:
            raise ConstraintError(path, f"{read.where}.reference_pose.position", "[x, y, z] in m")
        axis = read.args.get("axis", "z")
        return read.wrap(
            lambda: OverUnderConstraint(
                id=cid, name="over_receptacle", center=pose["position"], radius=radius, axis=axis
            )
        )
    raise AssertionError(cls_name)


SUPPORTED = (
    "HeightConstraint",
    "PlanarConstraint",
    "UprightConstraint",
    "OrientationConstraint",
    "ConeConstraint",
    "OverUnderConstraint",
)


def constraints_from_cairo_config(payload: Any, path: str | Path | None = None) -> ConstraintSet:
    """Map the ``constraints`` of a parsed cairo-lfd config to a :class:`ConstraintSet`."""
    path = None if path is None else Path(path)
    if not isinstance(payload, Mapping) or not isinstance(payload.get("constraints"), list):
        raise ConstraintError(path, "constraints", "a list of cairo-lfd constraints")
    constraints: list[Constraint] = []
    for index, entry in enumerate(payload["constraints"]):
        where = f"constraints[{index}]"
        if not isinstance(entry, Mapping):
            raise ConstraintError(path, where, "a JSON object with class and init_args")
        cls_name = entry.get("class")
        if cls_name not in SUPPORTED:
            raise ConstraintError(path, f"{where}.class", f"one of {', '.join(SUPPORTED)}")
        args = entry.get("init_args")
        if not isinstance(args, Mapping):
            raise ConstraintError(path, f"{where}.init_args", "a JSON object of arguments")
        read = _Reader(path, f"{where}.init_args", args)
        raw_id = read.get("constraint_id", "the numeric constraint id")
        if isinstance(raw_id, bool) or not isinstance(raw_id, int | str):
            raise ConstraintError(path, f"{where}.init_args.constraint_id", "an integer id")
        constraints.append(_convert(cls_name, str(raw_id), read, payload, path))
    try:
        return ConstraintSet(constraints)
    except ConstraintError as exc:
        raise ConstraintError(path, exc.field, exc.expected) from exc


def load_cairo_config(path: str | Path) -> ConstraintSet:
    """Read a cairo-lfd ``config.json`` (or ``.json.gz``) and import its constraints."""
    return constraints_from_cairo_config(read_json(path, error=ConstraintError), path)


def label_consistency(
    constraint_set: ConstraintSet, demo: Demonstration
) -> dict[str, dict[str, int]]:
    """For each constraint: frames labelled with it, and how many of those violate our test.

    Uses the demonstration's recorded poses. A high ``violating_frames`` count means the recorded
    labels and the constraint disagree (e.g. cup_pour's 5° upright, recorded as if ~20°): the user
    should see it and edit the constraint; nothing is changed here.
    """
    results = constraint_set.test_all(demo.positions, demo.quaternions_wxyz)
    report: dict[str, dict[str, int]] = {}
    for key, passes in results.items():
        labelled = np.array([key in ids for ids in demo.applied], dtype=bool)
        report[key] = {
            "labelled_frames": int(labelled.sum()),
            "violating_frames": int((labelled & ~passes).sum()),
        }
    return report
