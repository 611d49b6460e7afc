"""Thesis Domain II: the planar holonomic agent (x, y, θ) with line-tracking constraints.

The world is the cairo_2d_sim window, 1800×1000 px with y growing **downward**; the state is
:math:`q = (x, y, \\theta)` in pixels and degrees. Three constraints (data/README, thesis §4.4.2):

- ``c1``: the line x = 405, y ∈ [105, 805];
- ``c2``: *two* lines, y = 100 and y = 705, x ∈ [405, 1205], while the heading points at the
  target (805, 500) — a disjoint manifold: only the upper c1∩c2 intersection near (405, 100)
  reaches c3 (the lower line ends 200 px below c3's end), which is the intersection point
  dependency IPD-Relaxation must resolve;
- ``c3``: the line x = 1205, y ∈ [105, 505];

each with the tolerance ε = 50 px around its segments.

A domain built on the generic planners of :mod:`arc_editor.planning`: :mod:`.constraints` (the
line constraint, heading maths and the constraint-set file), :mod:`.space` (the planning space)
and :mod:`.data` (demonstrations → keyframe model, gold demonstration).
"""

from arc_editor.domains.agent2d.constraints import (
    EPSILON_PX,
    HEADING_TARGET_PX,
    HEADING_TOLERANCE_DEG,
    LineConstraint2D,
    domain2_constraints,
    heading_difference,
    load_constraints_2d,
    save_constraints_2d,
    target_heading,
    wrap_heading,
)
from arc_editor.domains.agent2d.data import (
    BANDWIDTH_PX,
    GOAL,
    START,
    AgentDemo,
    Domain2Data,
    downsample_indices,
    held_out_bandwidth_scores,
    load_domain2_problem,
    load_gold,
    prepare_domain2,
)
from arc_editor.domains.agent2d.space import AgentSpace

__all__ = [
    "BANDWIDTH_PX",
    "EPSILON_PX",
    "GOAL",
    "HEADING_TARGET_PX",
    "HEADING_TOLERANCE_DEG",
    "START",
    "AgentDemo",
    "AgentSpace",
    "Domain2Data",
    "LineConstraint2D",
    "domain2_constraints",
    "downsample_indices",
    "heading_difference",
    "held_out_bandwidth_scores",
    "load_constraints_2d",
    "load_domain2_problem",
    "load_gold",
    "prepare_domain2",
    "save_constraints_2d",
    "target_heading",
    "wrap_heading",
]
