"""A reconstruction's path certified after the fact, so that an edit never waits for it.

The editor reconstructs with ``certify=False`` (every interpolated state checked exactly, the
lines between waypoints not yet certified) and shows the ghosts and the path at once; then, off
the owner thread, :func:`certify_reconstruction` certifies each straight waypoint-to-waypoint
line by conservative advancement (:mod:`arc_editor.robot.certify`) and returns the same
reconstruction with any contact the states step over marked, exactly as ``certify=True`` would
have (the marking rule is :func:`~arc_editor.lfd.reconstruction.mark_certified_contacts`).
The caller installs it only if the reconstruction it certified is still the one on screen.
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from arc_editor.lfd.reconstruction import Reconstruction, mark_certified_contacts
from arc_editor.robot import CollisionWorld, Sawyer
from arc_editor.robot.certify import MotionVerdict

if TYPE_CHECKING:
    from arc_editor.scene import Scene


class Certification(NamedTuple):
    """The verdicts on a reconstruction's waypoint lines and the reconstruction they imply."""

    source: Reconstruction
    """The reconstruction that was certified (identity tells whether it is still current)."""
    certified: Reconstruction
    """``source`` with certified contacts marked (compliance and collisions recounted)."""
    verdicts: list[MotionVerdict]
    """One per waypoint line ``waypoints[i] → waypoints[i + 1]``."""
    seconds: float

    @property
    def free(self) -> bool:
        return all(v.free for v in self.verdicts)

    def summary(self) -> str:
        """One line for the status bar: free, or the first colliding line and its contact."""
        lines = len(self.verdicts)
        if self.free:
            return f"path certified collision-free ({lines} lines between waypoints)"
        colliding = [i for i, v in enumerate(self.verdicts) if not v.free]
        line = colliding[0]
        first = self.verdicts[line]
        start, end = self.source.waypoints[line], self.source.waypoints[line + 1]
        ends = f"keyframes {start.keyframe}→{end.keyframe}"
        contact = f"{first.link} against {first.obstacle}" if first.link else "a contact"
        where = f" at {100 * first.fraction:.0f} %" if first.fraction is not None else ""
        certainty = "" if first.certain else " (within the certifier's resolution)"
        return (
            f"certified: {len(colliding)} of {lines} lines collide — first {ends}: "
            f"{contact}{where}{certainty}"
        )


def certify_reconstruction(
    reconstruction: Reconstruction, robot: Sawyer, scene: Scene | None
) -> Certification:
    """Certify ``reconstruction``'s waypoint lines in ``scene`` (exact geometry, self-collision
    included); pure and thread-safe, so it can run on a worker."""
    began = time.perf_counter()
    path = reconstruction.path
    if path is None or len(reconstruction.waypoints) < 2:
        return Certification(reconstruction, reconstruction, [], time.perf_counter() - began)
    world = CollisionWorld.for_scene(robot, scene)
    verdicts = world.path_verdicts(np.array([w.q for w in reconstruction.waypoints]))
    before = path.collision if path.collision is not None else np.zeros(path.states, dtype=bool)
    collision = mark_certified_contacts(before, path.segment, verdicts)
    compliant = path.compliant & ~(collision & ~before)
    certified = reconstruction._replace(
        path=path._replace(compliant=compliant, collision=collision),
        compliance=float(np.mean(compliant)) if len(compliant) else 0.0,
        collisions=int(np.sum(collision)),
    )
    return Certification(reconstruction, certified, verdicts, time.perf_counter() - began)
