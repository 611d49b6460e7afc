"""The template registry: template name → constraint class, and the lookups built on it.

A template is one :class:`~arc_editor.constraints.base.Constraint` subclass in its own module and
one row of :data:`TEMPLATES`. Everything that goes from a name to a template — files
(:func:`constraint_from_json`), new constraints (``TEMPLATES[name].default_at``), cairo-lfd imports
(:func:`cairo_template`) — looks it up here, when it is called.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from arc_editor.constraints._checks import check_id, fail
from arc_editor.constraints.base import Constraint
from arc_editor.constraints.height import HeightConstraint
from arc_editor.constraints.orientation import OrientationConstraint
from arc_editor.constraints.over_under import OverUnderConstraint
from arc_editor.validation import describe

TEMPLATES: dict[str, type[Constraint]] = {
    cls.template: cls for cls in (HeightConstraint, OrientationConstraint, OverUnderConstraint)
}


def constraint_from_json(payload: Any) -> Constraint:
    """A constraint from ``{"id", "name"?, "template", "params"}``.

    Raises:
        ConstraintError: naming the field (``template``, ``params.radius`` …) and the expectation.
    """
    if not isinstance(payload, Mapping):
        raise fail("", f"a JSON object with id, template and params (got {describe(payload)})")
    for key in payload:
        if key not in ("id", "name", "template", "params"):
            raise fail(key, "one of the keys id, name, template, params")
    for key in ("id", "template", "params"):
        if key not in payload:
            raise fail(key, f"the required key {key!r} (missing)")
    identifier = check_id(payload["id"])
    template = payload["template"]
    if not isinstance(template, str) or template not in TEMPLATES:  # a list is not hashable
        raise fail("template", f"one of {', '.join(TEMPLATES)} (got {describe(template)})")
    name = payload.get("name", "")
    if not isinstance(name, str):
        raise fail("name", f"a string (got {describe(name)})")
    return TEMPLATES[template].from_params(identifier, payload["params"], name=name)


def cairo_classes() -> tuple[str, ...]:
    """The cairo-lfd constraint classes some template imports, in table order."""
    return tuple(name for cls in TEMPLATES.values() for name in cls.cairo_classes)


def cairo_template(cls_name: str) -> type[Constraint] | None:
    """The template whose :attr:`~arc_editor.constraints.base.Constraint.cairo_classes` lists
    ``cls_name``, or ``None``."""
    return next((cls for cls in TEMPLATES.values() if cls_name in cls.cairo_classes), None)
