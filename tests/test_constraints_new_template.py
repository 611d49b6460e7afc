"""A new template is one class and one row of the registry table.

:class:`BallConstraint` below is defined only here and put into
:data:`~arc_editor.constraints.registry.TEMPLATES` for the test; it then gets its defaults,
sliders, hologram, file round trip and cairo-lfd import through the code paths the built-in
templates use (the editor controller, :func:`hologram_nodes`,
:func:`constraints_from_cairo_config`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator
from typing import ClassVar, Self

import numpy as np
import pytest
from numpy.typing import ArrayLike, NDArray

from arc_editor.constraints import ConstraintSet, Terms, constraints_from_cairo_config
from arc_editor.constraints._checks import as_poses, check_positive, check_vector
from arc_editor.constraints.base import Constraint
from arc_editor.constraints.cairo_entry import CairoEntry
from arc_editor.constraints.gizmo import Slider, check_gizmo_pose, keep_vector, slider
from arc_editor.constraints.hologram import HologramPart, Polyline
from arc_editor.constraints.registry import TEMPLATES
from arc_editor.errors import ConstraintError
from arc_editor.ui.controller import EditorController
from arc_editor.ui.holograms import EDGE_COLOR, hologram_nodes

RING_SEGMENTS = 12


@dataclasses.dataclass(frozen=True, kw_only=True)
class BallConstraint(Constraint):
    """The tool origin stays within ``radius`` of ``center``.

    .. math:: r = \\lVert p - c \\rVert - \\rho
    """

    template: ClassVar[str] = "ball"
    cairo_classes: ClassVar[tuple[str, ...]] = ("SphereConstraint",)
    center: tuple[float, float, float]
    radius: float

    def _validate(self) -> None:
        self._set("center", check_vector(self.center, 3, "params.center"))
        self._set("radius", check_positive(self.radius, "params.radius", "m"))

    def terms(self, positions: NDArray[np.float64], quaternions_wxyz: NDArray[np.float64]) -> Terms:
        offset = positions - np.asarray(self.center)
        distance = np.linalg.norm(offset, axis=1)
        d_position = offset / np.where(distance > 0.0, distance, 1.0)[:, None]
        return Terms(
            (distance - self.radius)[:, None], d_position[:, None], np.zeros((len(offset), 1, 3))
        )

    def test(self, positions: ArrayLike, quaternions_wxyz: ArrayLike) -> NDArray[np.bool_]:
        p, _ = as_poses(positions, quaternions_wxyz)
        return np.linalg.norm(p - np.asarray(self.center), axis=1) <= self.radius

    def gizmo_pose(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        return np.asarray(self.center, dtype=float), np.array([1.0, 0.0, 0.0, 0.0])

    def with_gizmo_pose(self, position: ArrayLike, quaternion_wxyz: ArrayLike) -> Self:
        p, _ = check_gizmo_pose(position, quaternion_wxyz)
        return self.with_params(center=keep_vector(self.center, p))

    def sliders(self) -> list[Slider]:
        return [slider("radius", "radius", 0.01, 0.5, 0.01, self.radius, "m")]

    @classmethod
    def default_at(
        cls,
        constraint_id: str,
        position: NDArray[np.float64],
        quaternion_wxyz: NDArray[np.float64],
    ) -> Self:
        """A ball of 10 cm around the tool."""
        return cls(id=constraint_id, center=tuple(float(v) for v in position), radius=0.1)

    def hologram(
        self, tool_position: NDArray[np.float64] | None, extent: float
    ) -> list[HologramPart]:
        """Its equator, a closed ring."""
        angles = np.linspace(0.0, 2.0 * math.pi, RING_SEGMENTS + 1)
        ring = np.stack([np.cos(angles), np.sin(angles), np.zeros_like(angles)], axis=1)
        return [Polyline("equator", np.asarray(self.center) + self.radius * ring)]

    @classmethod
    def from_cairo(cls, entry: CairoEntry) -> Self:
        radius = entry.number("radius", "the radius (m)")
        center = entry.get("center", "[x, y, z] in m")
        return entry.wrap(lambda: cls(id=entry.id, name="ball", center=center, radius=radius))


@pytest.fixture
def ball() -> Iterator[None]:
    """``BallConstraint`` in the registry table for one test."""
    TEMPLATES["ball"] = BallConstraint
    try:
        yield
    finally:
        del TEMPLATES["ball"]


def test_a_registered_template_is_added_edited_and_drawn_by_the_editor(
    ball: None, controller: EditorController
) -> None:
    skill = controller.skill
    skill.select_keyframe(3)
    cid = skill.add_constraint("ball")
    assert cid == "ball_1"
    constraint = skill.editor.draft.constraints[cid]
    position, _ = skill.editor.waypoint_pose(3)
    assert constraint == BallConstraint(id=cid, center=tuple(position), radius=0.1)  # its default

    ring = controller.state.nodes[f"/holograms/{cid}/equator"]  # its hologram, drawn as edges
    assert ring.kind == "polyline" and ring.color == EDGE_COLOR
    points = np.asarray(ring.params["points"])
    np.testing.assert_allclose(np.linalg.norm(points - position, axis=1), 0.1)

    assert skill.set_slider(cid, "radius", 9.0) == 0.5  # its slider, clamped to its range
    grown = skill.editor.draft.constraints[cid]
    assert grown == constraint.with_params(radius=0.5)
    points = np.asarray(controller.state.nodes[f"/holograms/{cid}/equator"].params["points"])
    np.testing.assert_allclose(np.linalg.norm(points - position, axis=1), 0.5)

    lifted = position + np.array([0.0, 0.0, 0.2])
    assert skill.move_constraint(cid, lifted, [1.0, 0.0, 0.0, 0.0])  # its gizmo
    assert skill.editor.draft.constraints[cid].center == pytest.approx(tuple(lifted))

    saved = skill.editor.draft.constraints.to_json()  # its file form, through the table
    assert ConstraintSet.from_json(saved) == skill.editor.draft.constraints


def test_a_registered_template_draws_through_hologram_nodes(ball: None) -> None:
    nodes = hologram_nodes(
        BallConstraint(id="b", center=(0.5, 0.0, 0.3), radius=0.05), prefix="/holograms/b/"
    )
    assert [(n.name, n.kind) for n in nodes] == [("/holograms/b/equator", "polyline")]
    assert len(nodes[0].params["points"]) == RING_SEGMENTS + 1


def test_a_registered_template_imports_its_cairo_class(ball: None) -> None:
    args = {"constraint_id": 4, "radius": 0.2, "center": [0.6, 0.1, 0.2]}
    config = {"constraints": [{"class": "SphereConstraint", "init_args": args}]}
    imported = constraints_from_cairo_config(config)
    assert imported["4"] == BallConstraint(id="4", name="ball", center=(0.6, 0.1, 0.2), radius=0.2)
    args["radius"] = -1.0
    with pytest.raises(ConstraintError, match=r"constraints\[0\]\.init_args.*params\.radius"):
        constraints_from_cairo_config(config, "config.json")


def test_an_unregistered_cairo_class_is_refused_naming_the_known_ones() -> None:
    config = {"constraints": [{"class": "SphereConstraint", "init_args": {"constraint_id": 1}}]}
    with pytest.raises(ConstraintError, match="HeightConstraint, PlanarConstraint") as caught:
        constraints_from_cairo_config(config)
    assert "SphereConstraint" not in str(caught.value).split("one of", 1)[1]
