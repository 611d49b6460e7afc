"""Fit constraint parameters to the frames the demonstrations label with them (issue #14 part 1).

Recorded labels and a config can disagree (``cup_pour_repair``: 599 of the 652 frames labelled
upright violate the config's 5° cone). :func:`fit_constraints` proposes, for every constraint the
demonstrations label, the parameters its template's own ``fitted`` rule derives from those frames
(orientation: cone/twist angle at a quantile plus a margin in degrees, optionally the reference;
height: the labelled extreme minus a margin in metres; over-under: centre and radius). It is a
pure function: it returns the proposed :class:`ConstraintSet` and a per-constraint report, and
changes nothing, so a command can print it and an editor can apply it as one edit.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from arc_editor.constraints._fit_checks import check_quantile
from arc_editor.constraints.base import Constraint
from arc_editor.constraints.constraint_set import ConstraintSet
from arc_editor.demos.model import Demonstration
from arc_editor.errors import ConstraintError

DEFAULT_QUANTILE = 0.95
"""Fraction of a constraint's labelled frames the fitted angle/radius must admit (before the
margin): a few stray labels (a late button press) should not widen the constraint."""
DEFAULT_MARGIN_DEG = 2.0
"""Margin added to a fitted cone or twist angle (degrees)."""
DEFAULT_MARGIN_M = 0.01
"""Margin added to a fitted height plane or over-under radius (metres)."""
MAX_MARGIN_DEG = 90.0
MAX_MARGIN_M = 1.0
"""Largest margins accepted (a larger one is a typo, not a fit)."""


class FitEntry(NamedTuple):
    """What fitting did to one constraint.

    ``admitted_current`` / ``admitted_fitted`` count the labelled frames each parameter set's
    test passes; ``fitted`` is False (and ``new_params == old_params``) when the constraint has
    no labelled frame or no fitting rule, ``note`` saying which.
    """

    constraint_id: str
    name: str
    template: str
    labelled_frames: int
    admitted_current: int
    admitted_fitted: int
    old_params: dict[str, Any]
    new_params: dict[str, Any]
    fitted: bool
    note: str

    def to_json(self) -> dict[str, Any]:
        return self._asdict()


class FitReport(NamedTuple):
    """The proposal: the fitted set (every constraint, fitted or kept) and one entry per id."""

    constraints: ConstraintSet
    entries: tuple[FitEntry, ...]
    quantile: float
    margin_deg: float
    margin_m: float
    refit_reference: bool

    def entry(self, constraint_id: str) -> FitEntry:
        for item in self.entries:
            if item.constraint_id == constraint_id:
                return item
        raise KeyError(constraint_id)

    def to_json(self) -> dict[str, Any]:
        return {
            "quantile": self.quantile,
            "margin_deg": self.margin_deg,
            "margin_m": self.margin_m,
            "refit_reference": self.refit_reference,
            "constraints": [item.to_json() for item in self.entries],
        }


def _check_margin(value: float, limit: float, field: str, unit: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConstraintError(None, field, f"a number of {unit} in [0, {limit:g}] (got {value!r})")
    if not (0.0 <= float(value) <= limit):
        raise ConstraintError(None, field, f"a number of {unit} in [0, {limit:g}] (got {value})")
    return float(value)


def labelled_poses(
    demos: Sequence[Demonstration], constraint_id: str
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Positions (N, 3) and quaternions (N, 4) of every frame, over all demos, labelled with
    ``constraint_id`` (its id in the frame's ``applied`` set)."""
    positions, quaternions = [], []
    for demo in demos:
        mask = np.array([constraint_id in ids for ids in demo.applied], dtype=bool)
        if mask.any():
            positions.append(demo.positions[mask])
            quaternions.append(demo.quaternions_wxyz[mask])
    if not positions:
        return np.zeros((0, 3)), np.zeros((0, 4))
    return np.concatenate(positions), np.concatenate(quaternions)


def _admitted(constraint: Constraint, p: NDArray[np.float64], q: NDArray[np.float64]) -> int:
    return int(constraint.test(p, q).sum()) if len(p) else 0


def fit_constraints(
    constraints: ConstraintSet,
    demos: Sequence[Demonstration],
    *,
    quantile: float = DEFAULT_QUANTILE,
    margin_deg: float = DEFAULT_MARGIN_DEG,
    margin_m: float = DEFAULT_MARGIN_M,
    refit_reference: bool = False,
) -> FitReport:
    """Fit every labelled constraint of ``constraints`` to its labelled frames in ``demos``.

    Each template's ``fitted(positions, quaternions_wxyz, quantile=, margin=)`` holds its rule
    and maths; its ``fit_margin_unit`` ("deg" or "m") picks ``margin_deg`` or ``margin_m``.
    ``refit_reference`` also moves the orientation reference (over-under always refits its
    centre, as the issue asks; a height plane has no reference beyond its height).
    Constraints without labelled frames are kept and reported so.
    """
    level = check_quantile(quantile)
    margin_deg = _check_margin(margin_deg, MAX_MARGIN_DEG, "fit margin (degrees)", "degrees")
    margin_m = _check_margin(margin_m, MAX_MARGIN_M, "fit margin (metres)", "metres")
    fitted_set = constraints
    entries = []
    for cid, constraint in constraints.items():
        p, q = labelled_poses(demos, cid)
        current = _admitted(constraint, p, q)
        rule = getattr(constraint, "fitted", None)
        new, note = constraint, ""
        if len(p) == 0:
            note = "no labelled frame: kept as it is"
        elif rule is None:
            note = f"the {constraint.template} template has no fitting rule: kept as it is"
        else:
            unit = getattr(constraint, "fit_margin_unit", "m")
            margin = margin_deg if unit == "deg" else margin_m
            new = rule(p, q, quantile=level, margin=margin, refit_reference=refit_reference)
            fitted_set = fitted_set.with_constraint(new)
        entries.append(
            FitEntry(
                constraint_id=cid,
                name=constraint.name,
                template=constraint.template,
                labelled_frames=len(p),
                admitted_current=current,
                admitted_fitted=_admitted(new, p, q),
                old_params=constraint.params(),
                new_params=new.params(),
                fitted=new is not constraint,
                note=note,
            )
        )
    return FitReport(fitted_set, tuple(entries), level, margin_deg, margin_m, refit_reference)


def short_value(value: Any) -> str:
    """A parameter value as a person reads it: floats to 4 significant digits, lists bracketed."""
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, list | tuple):
        return "[" + ", ".join(short_value(v) for v in value) + "]"
    return str(value)


def parameter_changes(entry: FitEntry) -> str:
    """The changed parameters of ``entry`` as ``name old → new``, comma-separated."""
    changed = [k for k, v in entry.new_params.items() if entry.old_params.get(k) != v]
    return ", ".join(
        f"{k} {short_value(entry.old_params.get(k))} → {short_value(entry.new_params[k])}"
        for k in changed
    )


def format_fit_report(report: FitReport) -> str:
    """The report as lines: one per constraint, labelled / admitted now / admitted fitted, the
    changed parameters (old → new) or why it was kept."""
    lines = [
        f"fit to labels (quantile {report.quantile:g}, margin {report.margin_deg:g}° / "
        f"{report.margin_m:g} m{', reference refit' if report.refit_reference else ''}):",
        f"  {'id':4} {'name':16} {'template':12} {'labelled':>8} {'current':>8} {'fitted':>8}"
        "  change",
    ]
    for e in report.entries:
        change = (parameter_changes(e) or "no change") if e.fitted else e.note
        lines.append(
            f"  {e.constraint_id:4} {(e.name or '-'):16} {e.template:12} {e.labelled_frames:>8} "
            f"{e.admitted_current:>8} {e.admitted_fitted:>8}  {change}"
        )
    return "\n".join(lines)
