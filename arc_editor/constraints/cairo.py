"""Import the constraints of a cairo-lfd ``config.json``, and check them against labelled demos.

Each entry of the config's ``constraints`` list is ``{"class", "init_args"}``. The template whose
:attr:`~arc_editor.constraints.base.Constraint.cairo_classes` names the class (looked up in
:mod:`~arc_editor.constraints.registry`) builds the constraint from a
:class:`~arc_editor.constraints.cairo_entry.CairoEntry`. Each template's ``from_cairo`` documents
its mapping and the data it was checked on:

* ``HeightConstraint``, ``PlanarConstraint`` →
  :meth:`~arc_editor.constraints.height.HeightConstraint.from_cairo`;
* ``OrientationConstraint``, ``UprightConstraint``, ``ConeConstraint`` →
  :meth:`~arc_editor.constraints.orientation.OrientationConstraint.from_cairo`;
* ``OverUnderConstraint`` →
  :meth:`~arc_editor.constraints.over_under.OverUnderConstraint.from_cairo`.

Two dialects of ``init_args`` exist in the published configs, read by key in any order: the
current one names the id ``constraint_id`` (and the item ``item_id``); the older one (e.g.
``cc_lfd/transfer_learning``'s ``UprightConstraint``) names them ``id`` and ``item`` and adds the
cuff ``button`` that toggled the constraint. Items and buttons mean nothing here and are ignored;
an entry giving both ids must give the same one.

Ids become the cairo numeric ids as strings (``"1"``, ``"2"`` …) so they match the demonstrations'
applied ids. cairo-lfd quaternions are (x, y, z, w) and are converted to (w, x, y, z).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from arc_editor.constraints.base import Constraint
from arc_editor.constraints.cairo_entry import CairoEntry
from arc_editor.constraints.constraint_set import ConstraintSet
from arc_editor.constraints.registry import cairo_classes, cairo_template
from arc_editor.demos.model import Demonstration
from arc_editor.errors import ConstraintError
from arc_editor.fileio import read_json
from arc_editor.validation import describe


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
        template = cairo_template(cls_name) if isinstance(cls_name, str) else None
        if template is None:
            raise ConstraintError(path, f"{where}.class", f"one of {', '.join(cairo_classes())}")
        args = entry.get("init_args")
        if not isinstance(args, Mapping):
            raise ConstraintError(path, f"{where}.init_args", "a JSON object of arguments")
        read = CairoEntry(cls_name, "", args, f"{where}.init_args", payload, path)
        constraints.append(template.from_cairo(read._replace(id=_entry_id(read))))
    try:
        return ConstraintSet(constraints)
    except ConstraintError as exc:
        raise ConstraintError(path, exc.field, exc.expected) from exc


ID_KEYS: tuple[str, ...] = ("constraint_id", "id")
"""Where an entry's numeric id lives: the current dialect's key, then the older dialect's."""


def _entry_id(read: CairoEntry) -> str:
    """The entry's id as a string, from ``constraint_id`` or (older dialect) ``id``."""
    found = {key: read.args[key] for key in ID_KEYS if key in read.args}
    if not found:
        raise read.error(
            ID_KEYS[0],
            "the numeric constraint id, as constraint_id (or id, older dialect) (missing)",
        )
    for key, value in found.items():
        if isinstance(value, bool) or not isinstance(value, int | str):
            raise read.error(key, f"an integer id (got {describe(value)})")
    ids = {str(value) for value in found.values()}
    if len(ids) > 1:
        raise read.error(
            "id",
            f"the same id as constraint_id (got id {found['id']!r}, "
            f"constraint_id {found['constraint_id']!r})",
        )
    return ids.pop()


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
