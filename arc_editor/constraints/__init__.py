"""Constraints on the tool pose: templates, Boolean expressions, sets, cairo-lfd import, labels.

One template per module (:mod:`~arc_editor.constraints.height`,
:mod:`~arc_editor.constraints.orientation`, :mod:`~arc_editor.constraints.over_under`), all
derived from :class:`~arc_editor.constraints.base.Constraint` and listed in
:data:`~arc_editor.constraints.registry.TEMPLATES`. Each knows its terms, defaults, gizmo,
sliders, hologram and cairo-lfd import; the modules import one another without a cycle::

    _checks, _fit_checks, hologram, cairo_entry, expression   (no package imports)
    gizmo → _checks
    base → _checks, gizmo
    height, orientation, over_under → _checks, _fit_checks, base, cairo_entry, gizmo, hologram
    registry → _checks, base, templates
    constraint_set → _checks, base, expression, registry
    cairo → base, cairo_entry, constraint_set, registry
    annotation → constraint_set
    fit → _fit_checks, base, constraint_set, demos.model   (fitting to labels, issue #14)
    suggest → _checks, _fit_checks, base, constraint_set, templates, demos.model   (#14 part 2)
"""

from arc_editor.constraints.annotation import propagate_applied, toggle_applied
from arc_editor.constraints.base import Constraint, Terms
from arc_editor.constraints.cairo import (
    constraints_from_cairo_config,
    label_consistency,
    load_cairo_config,
)
from arc_editor.constraints.constraint_set import ConstraintSet
from arc_editor.constraints.expression import (
    And,
    Expression,
    ExpressionSyntaxError,
    Identifier,
    Not,
    Or,
    parse_expression,
)
from arc_editor.constraints.height import HeightConstraint
from arc_editor.constraints.orientation import CONE_AXIS, OrientationConstraint
from arc_editor.constraints.over_under import OverUnderConstraint
from arc_editor.constraints.registry import TEMPLATES, constraint_from_json

__all__ = [
    "CONE_AXIS",
    "TEMPLATES",
    "And",
    "Constraint",
    "ConstraintSet",
    "Expression",
    "ExpressionSyntaxError",
    "HeightConstraint",
    "Identifier",
    "Not",
    "Or",
    "OrientationConstraint",
    "OverUnderConstraint",
    "Terms",
    "constraint_from_json",
    "constraints_from_cairo_config",
    "label_consistency",
    "load_cairo_config",
    "parse_expression",
    "propagate_applied",
    "toggle_applied",
]
