"""The layout of scene files, as a tree of the shared validators of :mod:`arc_editor.validation`.

Scene files are written by people, so every rejection must say *where* (a key path such as
``obstacles[2].size``) and *what would have been accepted*. Rather than hundreds of ``if``s, the
layout is a tree of composable validators; a validator takes ``(value, path)``, returns the
cleaned value (tuples instead of lists, floats instead of ints) and raises :class:`Invalid`.
The combinators started here and now live in :mod:`arc_editor.validation`, shared by every
reader; this module keeps the scene-specific ones (names, colours, quaternions) and the layout.
Rules that tie several keys together (a cylinder needs two sizes, names are unique) live in
:mod:`arc_editor.scene.loader`.
"""

from __future__ import annotations

import math
from typing import Any

from arc_editor.geometry import UNIT_NORM_TOLERANCE as QUATERNION_TOLERANCE
from arc_editor.geometry import is_unit_norm
from arc_editor.validation import (
    Invalid,
    Key,
    Validator,
    boolean,
    child,
    integer,
    list_of,
    mapping_of,
    numbers,
    one_of,
    optional,
    record,
    string,
    vector,
)

__all__ = [
    "Invalid",
    "Key",
    "Validator",
    "boolean",
    "child",
    "colour",
    "integer",
    "list_of",
    "mapping_of",
    "name",
    "numbers",
    "one_of",
    "optional",
    "quaternion",
    "record",
    "string",
    "text",
    "vector",
]

SCHEMA_ID = "arc-editor/scene"
SCHEMA_VERSION = 1


def name() -> Validator:
    """A name shown in the GUI and used as a collision geom name: no spaces or slashes."""
    return string(pattern=r"[A-Za-z0-9_.\-]+", what="a name of letters, digits, '_', '-', '.'")


def text() -> Validator:
    """Any string, including empty (descriptions)."""
    return string(what="a string")


def quaternion() -> Validator:
    """A unit quaternion (w, x, y, z), within :data:`QUATERNION_TOLERANCE` of norm 1.

    Accepted values are renormalised only when they are not already unit to machine precision,
    so loading a saved file gives back exactly the same numbers.
    """
    four = vector(4, what="quaternion w, x, y, z")

    def check(value: Any, path: str) -> tuple[float, float, float, float]:
        quat = four(value, path)
        norm = math.sqrt(sum(c * c for c in quat))
        if not is_unit_norm(norm):
            raise Invalid(
                path,
                f"expected a unit quaternion (w, x, y, z) with norm 1 ± {QUATERNION_TOLERANCE},"
                f" got norm {norm:.6g}",
            )
        if abs(norm - 1.0) > 1e-12:
            quat = tuple(c / norm for c in quat)
        return quat  # type: ignore[return-value]

    return check


def colour() -> Validator:
    """``"#rrggbb"`` or ``"#rrggbbaa"`` (hex, as colour pickers show it)."""
    return string(
        pattern=r"#[0-9A-Fa-f]{6}([0-9A-Fa-f]{2})?", what='a colour "#rrggbb" or "#rrggbbaa"'
    )


# --- the scene layout (version 1) ------------------------------------------------------------

OBJECT_GEOMETRY: dict[str, str] = {
    "cup": "cylinder",
    "bowl": "cylinder",
    "plate": "cylinder",
    "receptacle": "cylinder",
    "glue_stick": "cylinder",
    "crate": "box",
    "mailbox": "box",
    "block": "box",
    "box": "box",
    "ball": "sphere",
}
"""Task-item kinds and the primitive each is drawn and collided as (its ``size`` follows it)."""

OBSTACLE_SHAPES = ("box", "cylinder", "sphere", "mesh")

SIZE_MEANING: dict[str, tuple[int, str]] = {
    "box": (3, "full extents x, y, z in m"),
    "cylinder": (2, "radius, length in m; axis = local z"),
    "sphere": (1, "radius in m"),
    "mesh": (3, "scale factors x, y, z of the mesh file"),
}
"""How many ``size`` values each shape takes and what they mean."""

IDENTITY_QUATERNION = (1.0, 0.0, 0.0, 0.0)
DEFAULT_COLOUR = "#9e9e9e"

POSE = record(
    {
        "position": Key(vector(3, what="x, y, z in m, robot base frame")),
        "quaternion_wxyz": Key(quaternion(), IDENTITY_QUATERNION),
    },
    what='a pose {"position": [x, y, z], "quaternion_wxyz": [w, x, y, z]}',
)

_ANY_SIZE = numbers(what="its meaning depends on the shape; see SIZE_MEANING")

TABLE = record(
    {
        "name": Key(name(), "table"),
        "pose": Key(POSE),
        "size": Key(vector(3, positive=True, what="full extents x, y, z in m")),
        "colour": Key(colour(), "#b08d5a"),
    }
)

OBJECT = record(
    {
        "name": Key(name()),
        "kind": Key(one_of(OBJECT_GEOMETRY)),
        "pose": Key(POSE),
        "size": Key(_ANY_SIZE),
        "colour": Key(colour(), DEFAULT_COLOUR),
        "collision": Key(boolean(), True),
    }
)

OBSTACLE = record(
    {
        "name": Key(name()),
        "shape": Key(one_of(OBSTACLE_SHAPES)),
        "pose": Key(POSE),
        "size": Key(optional(_ANY_SIZE), None),
        "mesh": Key(optional(string(what="a mesh file path relative to the scene file")), None),
        "colour": Key(colour(), DEFAULT_COLOUR),
        "enabled": Key(boolean(), True),
    }
)

POINT = record(
    {
        "position": Key(vector(3, what="x, y, z in m, robot base frame")),
        "quaternion_wxyz": Key(optional(quaternion()), None),
    }
)

SCENE = record(
    {
        "schema": Key(one_of([SCHEMA_ID])),
        "version": Key(integer()),
        "name": Key(name()),
        "description": Key(text(), ""),
        "robot_base": Key(
            POSE, {"position": (0.0, 0.0, 0.0), "quaternion_wxyz": IDENTITY_QUATERNION}
        ),
        "table": Key(optional(TABLE), None),
        "objects": Key(list_of(OBJECT), ()),
        "obstacles": Key(list_of(OBSTACLE), ()),
        "points": Key(mapping_of(POINT, key=name()), {}),
    },
    what="a scene object",
)
"""The whole file, after :func:`arc_editor.fileio.check_header` (so a file of another schema or
version says so instead of listing the keys it does not know)."""
