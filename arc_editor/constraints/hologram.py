"""A constraint's hologram as plain data: named shapes with their geometry in the base frame.

Each template's :meth:`~arc_editor.constraints.base.Constraint.hologram` returns a list of these
parts, derived from its own parameters and gizmo pose, so the hologram, the gizmo and the
classifier cannot disagree. The parts say *where* (metres, base frame); how they look (colour,
opacity, line width, arrow heads) is the UI's business (:mod:`arc_editor.ui.holograms`).

Shapes:

* :class:`Box` — a box of ``dimensions`` along its local axes, centred at ``center``.
* :class:`Cylinder` — ``radius`` and ``height`` along its local :math:`z`, centred at ``center``.
* :class:`Polyline` — a line through ``points`` (N, 3).
* :class:`Arrows` — N arrows, ``segments`` (N, 2, 3) from tail to head, all of ``length``.
* :class:`Cone` — an open surface of triangles (apex, rim[i], rim[i+1]) over a closed ``rim``.
* :class:`Fan` — a flat sector of triangles (apex, arc[i], arc[i+1]), a marker on a surface.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray


class Box(NamedTuple):
    """A box centred at ``center`` whose sides run along the local axes of ``quaternion_wxyz``."""

    name: str
    center: NDArray[np.float64]
    quaternion_wxyz: NDArray[np.float64]
    dimensions: tuple[float, float, float]


class Cylinder(NamedTuple):
    """A cylinder centred at ``center`` whose axis is the local :math:`z` of its rotation."""

    name: str
    center: NDArray[np.float64]
    quaternion_wxyz: NDArray[np.float64]
    radius: float
    height: float


class Polyline(NamedTuple):
    """A line through ``points`` (N, 3), in order."""

    name: str
    points: NDArray[np.float64]


class Arrows(NamedTuple):
    """Arrows from ``segments[:, 0]`` to ``segments[:, 1]`` (N, 2, 3), each ``length`` long."""

    name: str
    segments: NDArray[np.float64]
    length: float


class Cone(NamedTuple):
    """An open cone: the triangles (``apex``, ``rim[i]``, ``rim[i + 1]``) of a closed ring."""

    name: str
    apex: NDArray[np.float64]
    rim: NDArray[np.float64]


class Fan(NamedTuple):
    """A flat sector: the triangles (``apex``, ``arc[i]``, ``arc[i + 1]``) of an open arc."""

    name: str
    apex: NDArray[np.float64]
    arc: NDArray[np.float64]


HologramPart = Box | Cylinder | Polyline | Arrows | Cone | Fan
"""One named shape of a hologram."""
