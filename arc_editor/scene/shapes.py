"""A collision shape: one static obstacle as plain geometry, what a scene hands a collision world.

It lives with the scene (which produces it, :meth:`~arc_editor.scene.Scene.collision_shapes`)
rather than with the collision backend (which consumes it), so the scene never imports a
collision library and :mod:`arc_editor.robot.collision` depends on the scene, not the reverse.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import NDArray

ShapeKind = Literal["box", "cylinder", "sphere", "mesh"]


@dataclass(frozen=True)
class CollisionShape:
    """A static obstacle in the robot base frame.

    ``size``: box → full extents (x, y, z); cylinder → (radius, length) along its local z;
    sphere → (radius,); mesh → unused (``vertices``/``faces`` give the shape).
    """

    name: str
    kind: ShapeKind
    position: tuple[float, float, float]
    quaternion_wxyz: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
    size: tuple[float, ...] = ()
    vertices: NDArray[np.float64] | None = field(default=None, compare=False)
    faces: NDArray[np.int32] | None = field(default=None, compare=False)
