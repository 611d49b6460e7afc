"""The template registry: template name → constraint class, and the JSON entry point."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from arc_editor.constraints.base import Constraint, check_id, fail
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
