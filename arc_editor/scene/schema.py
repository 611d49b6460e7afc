"""A small declarative validator for hand-edited JSON files, and the layout of scene files.

Scene files are written by people, so every rejection must say *where* (a key path such as
``obstacles[2].size``) and *what would have been accepted*. Rather than hundreds of ``if``s, each
layout is a tree of composable validators; a validator takes ``(value, path)``, returns the
cleaned value (tuples instead of lists, floats instead of ints) and raises :class:`Invalid`.
Rules that tie several keys together (a cylinder needs two sizes, names are unique) live in
:mod:`arc_editor.scene.loader`.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Any

SCHEMA_ID = "arc-editor/scene"
SCHEMA_VERSION = 1
QUATERNION_TOLERANCE = 1e-3
"""How far ``‖q‖`` may be from 1 before a quaternion is rejected (typing rounds digits)."""

Validator = Callable[[Any, str], Any]


class Invalid(Exception):  # noqa: N818 - an outcome of validation, re-raised as SceneError
    """A value does not fit its layout: ``path`` is the key path, ``expected`` the fix."""

    def __init__(self, path: str, expected: str) -> None:
        super().__init__(f"{path}: {expected}")
        self.path = path
        self.expected = expected


def child(path: str, key: str | int) -> str:
    """The key path of ``key`` inside ``path`` (``obstacles`` + 2 → ``obstacles[2]``)."""
    if isinstance(key, int):
        return f"{path}[{key}]"
    return f"{path}.{key}" if path else key


def _kind(value: Any) -> str:
    """A JSON type name for error messages (people read JSON, not Python)."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, int | float):
        return "a number"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, list | tuple):
        return "a list"
    if isinstance(value, dict):
        return "an object"
    return type(value).__name__


def _shown(value: Any) -> str:
    """A short rendering of a bad value: lists and numbers as written, the rest by type."""
    if isinstance(value, list | tuple) and len(value) <= 8:
        return str(list(value))
    if isinstance(value, str) and len(value) <= 40:
        return repr(value)
    return _kind(value)


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def number(*, positive: bool = False, unit: str = "") -> Validator:
    """A finite number (JSON ints accepted) → ``float``; ``positive`` requires > 0."""
    suffix = f" ({unit})" if unit else ""
    expected = ("a positive number" if positive else "a finite number") + suffix

    def check(value: Any, path: str) -> float:
        if not _is_number(value) or not math.isfinite(value):
            raise Invalid(path, f"expected {expected}, got {_kind(value)}")
        if positive and value <= 0:
            raise Invalid(path, f"expected {expected}, got {value}")
        return float(value)

    return check


def integer() -> Validator:
    """A JSON integer (``1``, not ``1.0`` or ``true``)."""

    def check(value: Any, path: str) -> int:
        if not isinstance(value, int) or isinstance(value, bool):
            raise Invalid(path, f"expected an integer, got {_kind(value)}")
        return value

    return check


def string(*, pattern: str | None = None, what: str = "a non-empty string") -> Validator:
    """A string; ``pattern`` (a regular expression) must match all of it."""
    compiled = re.compile(pattern) if pattern else None

    def check(value: Any, path: str) -> str:
        if not isinstance(value, str):
            raise Invalid(path, f"expected {what}, got {_kind(value)}")
        if compiled is not None and not compiled.fullmatch(value):
            raise Invalid(path, f"expected {what}, got {value!r}")
        return value

    return check


def name() -> Validator:
    """A name shown in the GUI and used as a collision geom name: no spaces or slashes."""
    return string(pattern=r"[A-Za-z0-9_.\-]+", what="a name of letters, digits, '_', '-', '.'")


def text() -> Validator:
    """Any string, including empty (descriptions)."""
    return string(what="a string")


def boolean() -> Validator:
    """``true`` or ``false`` (not 0/1: a typo should not toggle an obstacle)."""

    def check(value: Any, path: str) -> bool:
        if not isinstance(value, bool):
            raise Invalid(path, f"expected true or false, got {_kind(value)}")
        return value

    return check


def one_of(choices: Iterable[str]) -> Validator:
    """One string of a closed set (shape, kind)."""
    allowed = tuple(choices)
    listed = ", ".join(repr(c) for c in allowed)

    def check(value: Any, path: str) -> str:
        if not isinstance(value, str) or value not in allowed:
            shown = repr(value) if isinstance(value, str) else _kind(value)
            raise Invalid(path, f"expected one of {listed}, got {shown}")
        return value

    return check


def vector(lengths: int | tuple[int, ...], *, positive: bool = False, what: str = "") -> Validator:
    """A list of ``lengths`` numbers → tuple of floats; ``positive`` requires every entry > 0."""
    allowed = (lengths,) if isinstance(lengths, int) else lengths
    count = " or ".join(str(n) for n in allowed)
    expected = f"a list of {count} {'positive ' if positive else ''}numbers"
    if what:
        expected += f" ({what})"

    def check(value: Any, path: str) -> tuple[float, ...]:
        if not isinstance(value, list | tuple) or len(value) not in allowed:
            got = f"{len(value)} values" if isinstance(value, list | tuple) else _kind(value)
            raise Invalid(path, f"expected {expected}, got {got}")
        for item in value:
            if not _is_number(item) or not math.isfinite(item) or (positive and item <= 0):
                raise Invalid(path, f"expected {expected}, got {value}")
        return tuple(float(item) for item in value)

    return check


def numbers(*, what: str = "") -> Validator:
    """A list of finite numbers of any length → tuple of floats (length checked by the caller)."""
    expected = "a list of numbers" + (f" ({what})" if what else "")

    def check(value: Any, path: str) -> tuple[float, ...]:
        if not isinstance(value, list | tuple) or not all(
            _is_number(item) and math.isfinite(item) for item in value
        ):
            raise Invalid(path, f"expected {expected}, got {_shown(value)}")
        return tuple(float(item) for item in value)

    return check


def quaternion() -> Validator:
    """A unit quaternion (w, x, y, z), within :data:`QUATERNION_TOLERANCE` of norm 1.

    Accepted values are renormalised only when they are not already unit to machine precision,
    so loading a saved file gives back exactly the same numbers.
    """
    four = vector(4, what="quaternion w, x, y, z")

    def check(value: Any, path: str) -> tuple[float, float, float, float]:
        quat = four(value, path)
        norm = math.sqrt(sum(c * c for c in quat))
        if abs(norm - 1.0) > QUATERNION_TOLERANCE:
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


def list_of(item: Validator) -> Validator:
    """A JSON list whose every entry passes ``item`` → tuple."""

    def check(value: Any, path: str) -> tuple[Any, ...]:
        if not isinstance(value, list | tuple):
            raise Invalid(path, f"expected a list, got {_kind(value)}")
        return tuple(item(entry, child(path, index)) for index, entry in enumerate(value))

    return check


def mapping_of(item: Validator, *, key: Validator | None = None) -> Validator:
    """A JSON object of arbitrary keys (checked by ``key``) whose values pass ``item``."""

    def check(value: Any, path: str) -> dict[str, Any]:
        if not isinstance(value, dict):
            raise Invalid(path, f"expected an object, got {_kind(value)}")
        out = {}
        for entry_key, entry in value.items():
            entry_path = child(path, entry_key)
            if key is not None:
                key(entry_key, entry_path)
            out[entry_key] = item(entry, entry_path)
        return out

    return check


_REQUIRED = object()


@dataclass(frozen=True)
class Key:
    """One key of a :func:`record`: its validator and, if optional, its default."""

    check: Validator
    default: Any = _REQUIRED

    @property
    def required(self) -> bool:
        """Whether the key must be present."""
        return self.default is _REQUIRED


def record(keys: Mapping[str, Key], *, what: str = "an object") -> Validator:
    """A JSON object with exactly ``keys``: unknown keys and missing required keys are errors.

    Returns a dict with every key, defaults filled in. Unknown keys are rejected (not ignored)
    because a misspelt ``"enabeld": false`` would otherwise silently keep an obstacle enabled.
    """
    known = ", ".join(keys)

    def check(value: Any, path: str) -> dict[str, Any]:
        if not isinstance(value, dict):
            raise Invalid(path, f"expected {what}, got {_kind(value)}")
        for entry_key in value:
            if entry_key not in keys:
                raise Invalid(child(path, entry_key), f"unknown key; known keys here: {known}")
        out = {}
        for entry_key, spec in keys.items():
            if entry_key in value:
                out[entry_key] = spec.check(value[entry_key], child(path, entry_key))
            elif spec.required:
                raise Invalid(child(path, entry_key), "missing required key")
            else:
                out[entry_key] = spec.default
        return out

    return check


def optional(check: Validator) -> Validator:
    """``null`` or a value passing ``check``."""

    def wrapped(value: Any, path: str) -> Any:
        return None if value is None else check(value, path)

    return wrapped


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

HEADER = record(
    {"schema": Key(one_of([SCHEMA_ID])), "version": Key(integer())},
    what="a scene object",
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
"""The whole file. Validated in two steps: :data:`HEADER` first, so a file of another schema or
version says so instead of listing the keys it does not know."""


def check_header(payload: Any) -> None:
    """Reject another file type or version before looking at the rest of the file."""
    if not isinstance(payload, dict):
        raise Invalid("", f"expected a scene object, got {_kind(payload)}")
    header = {key: payload[key] for key in ("schema", "version") if key in payload}
    values = HEADER(header, "")
    if values["version"] != SCHEMA_VERSION:
        raise Invalid("version", f"expected {SCHEMA_VERSION}, got {values['version']}")
