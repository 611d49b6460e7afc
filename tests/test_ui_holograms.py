"""Constraint holograms: shapes measured from the nodes agree with the constraint that drew them."""

from __future__ import annotations

import json
import math
import socket
from collections.abc import Iterator

import numpy as np
import pytest
import viser

from arc_editor.constraints import (
    Constraint,
    HeightConstraint,
    OrientationConstraint,
    OverUnderConstraint,
)
from arc_editor.constraints.base import axis_vector
from arc_editor.geometry import quat_to_matrix
from arc_editor.robot import Sawyer
from arc_editor.ui.holograms import HOLOGRAM_COLOR, hologram_nodes
from arc_editor.ui.render import ViserRenderer
from arc_editor.ui.state import Node, SceneState

TOOL = np.array([0.55, 0.12, 0.42])
OPPOSITE = {"above": "below", "below": "above"}


def axis_angle(axis: list[float], angle: float) -> np.ndarray:
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    return np.r_[math.cos(angle / 2), math.sin(angle / 2) * a]


def quat_product(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.r_[a[0] * b[0] - a[1:] @ b[1:], a[0] * b[1:] + b[0] * a[1:] + np.cross(a[1:], b[1:])]


def by_part(nodes: list[Node]) -> dict[str, Node]:
    return {node.name.rsplit("/", 1)[1]: node for node in nodes}


HEIGHT = HeightConstraint(id="table", reference_height=0.3)
TILTED = HeightConstraint(id="ramp", reference_height=0.25, axis=(0.0, 0.6, 0.8), direction="below")
ORIENT = OrientationConstraint(
    id="upright", reference_quaternion_wxyz=tuple(axis_angle([1, 1, 0], 2.0)), max_angle_deg=25
)
TWIST = ORIENT.with_params(id="twist", axis="x", max_twist_deg=30)
BOWL = OverUnderConstraint(
    id="bowl", center=(0.6, -0.1, 0.05), radius=0.07, height_min=0.05, height_max=0.35
)
OPEN_BOWL = OverUnderConstraint(id="open", center=(0.5, 0.2, 0.1), radius=0.04, axis=(0, 0.6, 0.8))
ALL: list[Constraint] = [HEIGHT, TILTED, ORIENT, TWIST, BOWL, OPEN_BOWL]


@pytest.mark.parametrize(
    ("constraint", "kinds"),
    [
        (HEIGHT, {"plane": "box", "outline": "polyline", "arrows": "arrows"}),
        (ORIENT, {"cone": "mesh", "rim": "polyline"}),
        (TWIST, {"cone": "mesh", "rim": "polyline", "fan": "mesh"}),
        (BOWL, {"cylinder": "cylinder", "axis": "polyline"}),
    ],
    ids=lambda v: v.id if isinstance(v, Constraint) else "",
)
def test_node_kinds_and_names(constraint: Constraint, kinds: dict[str, str]) -> None:
    nodes = hologram_nodes(constraint, prefix=f"/holograms/{constraint.id}/", tool_position=TOOL)
    assert {n.name: n.kind for n in nodes} == {
        f"/holograms/{constraint.id}/{part}": kind for part, kind in kinds.items()
    }
    surfaces = [n for n in nodes if n.kind in ("box", "mesh", "cylinder")]
    assert all(n.color == HOLOGRAM_COLOR and 0.2 <= n.opacity <= 0.6 for n in surfaces)
    edges = [n for n in nodes if n.kind in ("polyline", "arrows")]
    assert all(n.opacity > max(s.opacity for s in surfaces) for n in edges)


@pytest.mark.parametrize("constraint", ALL, ids=lambda c: c.id)
def test_every_node_is_json(constraint: Constraint) -> None:
    for tool in (None, TOOL):
        for node in hologram_nodes(constraint, prefix="/h", tool_position=tool):
            text = json.dumps(node.to_dict())
            assert json.loads(text)["name"] == node.name


# --------------------------------------------------------------------------- height


def arrows_of(nodes: list[Node]) -> np.ndarray:
    return np.asarray(by_part(nodes)["arrows"].params["points"])


@pytest.mark.parametrize("constraint", [HEIGHT, TILTED], ids=lambda c: c.id)
def test_height_plane_lies_on_the_plane(constraint: HeightConstraint) -> None:
    n = axis_vector(constraint.axis)
    for tool in (None, TOOL):
        parts = by_part(hologram_nodes(constraint, prefix="/h", tool_position=tool, extent=0.5))
        plane = parts["plane"]
        center = np.asarray(plane.position)
        assert center @ n == pytest.approx(constraint.reference_height)
        np.testing.assert_allclose(quat_to_matrix(np.asarray(plane.quaternion_wxyz))[:, 2], n)
        assert plane.params["dimensions"] == pytest.approx([0.5, 0.5, 0.002])
        if tool is not None:  # under/over the tool: the offset from the tool is along n only
            offset = TOOL - center
            np.testing.assert_allclose(offset - (offset @ n) * n, 0.0, atol=1e-12)
        outline = np.asarray(parts["outline"].params["points"])
        np.testing.assert_allclose(outline @ n, constraint.reference_height)
        side = np.linalg.norm(outline[1] - outline[0])
        assert side == pytest.approx(0.5)


@pytest.mark.parametrize("constraint", [HEIGHT, TILTED], ids=lambda c: c.id)
def test_height_arrows_point_to_the_valid_side(constraint: HeightConstraint) -> None:
    n = axis_vector(constraint.axis)
    for c in (
        constraint,
        constraint.with_params(direction=OPPOSITE[constraint.direction]),
    ):
        arrows = arrows_of(hologram_nodes(c, prefix="/h", tool_position=TOOL))
        assert arrows.shape[1:] == (2, 3) and 3 <= len(arrows) <= 5
        starts, ends = arrows[:, 0], arrows[:, 1]
        np.testing.assert_allclose(starts @ n, c.reference_height)
        directions = (ends - starts) @ n
        expected_sign = 1.0 if c.direction == "above" else -1.0
        assert np.all(np.sign(directions) == expected_sign)
        np.testing.assert_allclose(ends - starts, np.outer(directions, n), atol=1e-12)
        identity = np.tile([1.0, 0.0, 0.0, 0.0], (len(ends), 1))
        assert c.test(ends, identity).all()  # the heads are on the allowed side
        assert not c.test(starts - 0.01 * expected_sign * n, identity).any()


def test_flipping_the_direction_flips_the_arrows() -> None:
    above = arrows_of(hologram_nodes(HEIGHT, prefix="/h"))
    below = arrows_of(hologram_nodes(HEIGHT.with_params(direction="below"), prefix="/h"))
    np.testing.assert_allclose(above[:, 0], below[:, 0])
    np.testing.assert_allclose(above[:, 1] - above[:, 0], -(below[:, 1] - below[:, 0]))


def test_moving_the_height_gizmo_moves_the_plane_hologram() -> None:
    position, q = HEIGHT.gizmo_pose()
    lifted = HEIGHT.with_gizmo_pose(position + np.array([0.0, 0.0, 0.2]), q)
    plane = by_part(hologram_nodes(lifted, prefix="/h"))["plane"]
    assert plane.position == pytest.approx((0.0, 0.0, 0.5))


# --------------------------------------------------------------------------- orientation


def cone_of(nodes: list[Node]) -> tuple[np.ndarray, np.ndarray]:
    cone = by_part(nodes)["cone"]
    vertices = np.asarray(cone.params["vertices"])
    faces = np.asarray(cone.params["faces"])
    assert faces.min() >= 0 and faces.max() < len(vertices)
    return vertices, faces


@pytest.mark.parametrize("angle_deg", [5.0, 25.0, 60.0, 90.0, 120.0, 170.0])
def test_cone_half_angle_is_max_angle(angle_deg: float) -> None:
    c = ORIENT.with_params(max_angle_deg=angle_deg)
    vertices, faces = cone_of(hologram_nodes(c, prefix="/h", tool_position=TOOL))
    assert len(vertices) <= 66 and len(faces) <= 2 * 64
    np.testing.assert_allclose(vertices[0], TOOL)  # apex at the tool
    rays = vertices[1:] - TOOL
    axis = c.reference_axis
    axial = rays @ axis
    radial = np.linalg.norm(rays - np.outer(axial, axis), axis=1)
    np.testing.assert_allclose(np.arctan2(radial, axial), math.radians(angle_deg), atol=1e-9)
    assert np.linalg.norm(rays, axis=1) == pytest.approx(0.15)


def test_cone_rim_is_the_classifier_boundary() -> None:
    """A tool whose axis points along any rim ray is exactly at θ = θ_max for the constraint."""
    vertices, _ = cone_of(hologram_nodes(TWIST, prefix="/h"))
    ref = TWIST.reference_axis
    quats = []
    for ray in vertices[1:]:
        u = ray / np.linalg.norm(ray)
        turn = np.cross(ref, u)
        angle = math.atan2(np.linalg.norm(turn), ref @ u)
        quats.append(
            quat_product(axis_angle(list(turn), angle), np.asarray(TWIST.reference_quaternion_wxyz))
        )
    theta, _ = TWIST.angles(np.zeros((len(quats), 3)), np.array(quats))
    np.testing.assert_allclose(theta, TWIST.max_angle, atol=1e-9)


def test_cone_axis_follows_the_reference_orientation() -> None:
    for quat, tool_axis in (
        (axis_angle([1, 0, 0], 0.0), "z"),
        (axis_angle([1, 0, 0], math.pi / 2), "z"),
        (axis_angle([0.3, -1, 0.5], 2.4), "z"),
        (axis_angle([0.3, -1, 0.5], 2.4), "y"),
    ):
        c = ORIENT.with_params(reference_quaternion_wxyz=tuple(quat), axis=tool_axis)
        vertices, _ = cone_of(hologram_nodes(c, prefix="/h"))
        mean = (vertices[1:-1]).mean(axis=0)  # rim is closed: skip the repeated last vertex
        expected = quat_to_matrix(quat) @ axis_vector(tool_axis)
        np.testing.assert_allclose(mean / np.linalg.norm(mean), expected, atol=1e-9)
    with_default = cone_of(hologram_nodes(ORIENT, prefix="/h"))[0]
    np.testing.assert_allclose(with_default[0], 0.0)  # apex at the origin without a tool


def test_twist_fan_spans_plus_minus_max_twist_about_the_axis() -> None:
    parts = by_part(hologram_nodes(TWIST, prefix="/h", tool_position=TOOL))
    fan = np.asarray(parts["fan"].params["vertices"])
    np.testing.assert_allclose(fan[0], TOOL)
    rays = fan[1:] - TOOL
    axis = TWIST.reference_axis
    np.testing.assert_allclose(rays @ axis, 0.0, atol=1e-12)  # flat, perpendicular to the axis
    first, last = rays[0], rays[-1]
    spread = math.atan2(np.cross(first, last) @ axis, first @ last)
    assert spread == pytest.approx(2 * TWIST.max_twist)
    # the middle ray is the reference tool frame's y axis (perpendicular to the tool axis x) …
    reference = np.asarray(TWIST.reference_quaternion_wxyz)
    middle = rays[len(rays) // 2]
    np.testing.assert_allclose(middle / np.linalg.norm(middle), quat_to_matrix(reference)[:, 1])
    # … and the edges are where that axis goes when the tool twists by ±φ_max: the twist bound
    for sign, edge in ((1.0, last), (-1.0, first)):
        twisted = quat_product(reference, axis_angle([1, 0, 0], sign * TWIST.max_twist))
        np.testing.assert_allclose(quat_to_matrix(twisted)[:, 1], edge / np.linalg.norm(edge))
        theta, phi = TWIST.angles(np.zeros((1, 3)), twisted[None])
        assert theta[0] == pytest.approx(0.0, abs=1e-7) and phi[0] == pytest.approx(TWIST.max_twist)
    assert "fan" not in by_part(hologram_nodes(ORIENT, prefix="/h"))


# --------------------------------------------------------------------------- over-under


def test_cylinder_spans_the_height_bounds() -> None:
    cylinder = by_part(hologram_nodes(BOWL, prefix="/h", tool_position=TOOL))["cylinder"]
    assert cylinder.params == {"radius": 0.07, "height": pytest.approx(0.3)}
    np.testing.assert_allclose(cylinder.position, [0.6, -0.1, 0.25])
    np.testing.assert_allclose(
        quat_to_matrix(np.asarray(cylinder.quaternion_wxyz))[:, 2], [0, 0, 1]
    )


def test_cylinder_surface_is_the_validity_boundary() -> None:
    cylinder = by_part(hologram_nodes(OPEN_BOWL, prefix="/h", extent=0.4))["cylinder"]
    n = axis_vector(OPEN_BOWL.axis)
    rotation = quat_to_matrix(np.asarray(cylinder.quaternion_wxyz))
    np.testing.assert_allclose(rotation[:, 2], n, atol=1e-12)  # viser cylinders run along local z
    np.testing.assert_allclose(cylinder.position, OPEN_BOWL.center)  # unbounded: centred
    assert cylinder.params["height"] == pytest.approx(0.4)
    side = rotation[:, 0]
    middle = np.asarray(cylinder.position)
    probes = middle + np.outer([0.99, 1.01], cylinder.params["radius"] * side)
    assert OPEN_BOWL.test(probes, np.tile([1.0, 0, 0, 0], (2, 1))).tolist() == [True, False]


def test_half_bounded_cylinder_extends_by_extent() -> None:
    low_only = BOWL.with_params(height_max=None)
    cylinder = by_part(hologram_nodes(low_only, prefix="/h", extent=0.5))["cylinder"]
    assert cylinder.params["height"] == pytest.approx(0.5)
    assert cylinder.position[2] == pytest.approx(0.05 + 0.05 + 0.25)


def test_bad_arguments_are_rejected() -> None:
    with pytest.raises(ValueError, match="tool_position"):
        hologram_nodes(HEIGHT, prefix="/h", tool_position=[0.0, math.nan, 0.0])
    with pytest.raises(ValueError, match="extent"):
        hologram_nodes(HEIGHT, prefix="/h", extent=0.0)


# --------------------------------------------------------------------------- rendering


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


@pytest.fixture(scope="module")
def renderer() -> Iterator[ViserRenderer]:
    server = viser.ViserServer(host="127.0.0.1", port=free_port(), verbose=False)
    try:
        yield ViserRenderer(server, Sawyer())
    finally:
        server.stop()


def sent_names(server: viser.ViserServer) -> dict[str, set[str]]:
    """Message types viser queued for each scene-node name."""
    buffer = server._websock_server.get_message_buffer()
    names: dict[str, set[str]] = {}
    for message in list(buffer.message_from_id.values()):
        name = getattr(message, "name", None)
        if isinstance(name, str):
            names.setdefault(name, set()).add(type(message).__name__)
    return names


def test_every_hologram_renders(renderer: ViserRenderer) -> None:
    state = SceneState()
    for constraint in ALL:
        for node in hologram_nodes(
            constraint, prefix=f"/holograms/{constraint.id}", tool_position=TOOL
        ):
            state.put(node)
    assert renderer.sync(state) == len(state.nodes)
    sent = sent_names(renderer.server)
    for name, node in state.nodes.items():
        assert name in renderer._handles
        assert name in sent, f"{name} was never sent to viser"
        if node.kind == "arrows":
            assert "ArrowMessage" in sent[name]
    # a gizmo drag that only lifts the plane moves its handle instead of replacing it
    plane = "/holograms/table/plane"
    handle = renderer._handles[plane]
    position, q = HEIGHT.gizmo_pose()
    lifted = HEIGHT.with_gizmo_pose(position + np.array([0.0, 0.0, 0.1]), q)
    for node in hologram_nodes(lifted, prefix="/holograms/table", tool_position=TOOL):
        state.put(node)
    renderer.sync(state)
    assert renderer._handles[plane] is handle
    assert tuple(handle.position) == pytest.approx((TOOL[0], TOOL[1], 0.4))
    state.remove("/holograms")
    renderer.sync(state)
    assert not renderer._handles
