"""One exception hierarchy for every error a user can cause or fix.

Every error that comes from a file names the file, the field (a key path such as
``obstacles[2].size``) and what was expected, so the message alone tells the user what to change.
"""

from __future__ import annotations

from pathlib import Path


class ArcEditorError(Exception):
    """Base class of every error raised on purpose by ARC Editor."""


class RobotAssetsMissingError(ArcEditorError):
    """The Sawyer URDF or gripper meshes (shipped by robosuite) cannot be found."""


class DataDirectoryError(ArcEditorError):
    """The real data is needed but no directory is given or configured.

    The message names the two fixes: the command's ``--data DIR`` and ``$ARC_EDITOR_DATA``.
    """


class InputFileError(ArcEditorError):
    """A user file (scene, demonstration, constraint set, skill) is malformed.

    Attributes:
        path: the file, or ``None`` for in-memory data.
        field: key path inside the file (``"frames[12].q"``), or ``""`` for the whole file.
        expected: what would have been accepted.
    """

    def __init__(self, path: str | Path | None, field: str, expected: str) -> None:
        self.path = None if path is None else Path(path)
        self.field = field
        self.expected = expected
        where = str(self.path) if self.path is not None else "<data>"
        if field:
            where += f": {field}"
        super().__init__(f"{where}: {expected}")


class SceneError(InputFileError):
    """A scene file is malformed."""


class DemonstrationError(InputFileError):
    """A demonstration file is malformed."""


class ConstraintError(InputFileError):
    """A constraint, a constraint set file or a constraint expression is malformed."""


class SweepResultsError(InputFileError):
    """A benchmark sweep's results file cannot be started or resumed (it exists, or it holds
    the results of other settings, or a line is not a trial row)."""


class LfdError(ArcEditorError):
    """Learning or reconstructing a skill failed (the message says which keyframe and why)."""


class LearningParameterError(LfdError):
    """A learning parameter is missing its type or bounds; ``name`` says which one."""

    def __init__(self, name: str, message: str) -> None:
        self.name = name
        super().__init__(message)


class PlanningError(ArcEditorError):
    """A planning request that cannot be carried out as asked (unknown constraint, bad input)."""


class ParameterError(ArcEditorError, ValueError):
    """A numeric parameter given in code is out of range (a loop rate of 0, NaN or inf).

    Also a :class:`ValueError`, which is what such checks raised before this class existed.
    """


class TrajectoryFileError(InputFileError):
    """A planned-trajectory file is malformed or from another schema version."""


class PlanningCancelled(PlanningError):  # noqa: N818 -- a stop on request, not an error
    """A plan stopped because its caller cancelled it (a newer request or a changed model).

    Not a failure of the plan: callers that cancelled drop it; it is never a "reason" in a
    result. ``reason`` is what the canceller gave (may be empty).
    """

    def __init__(self, reason: str = "") -> None:
        self.reason = reason
        super().__init__(f"planning cancelled: {reason}" if reason else "planning cancelled")

    def __reduce__(self) -> tuple[type[PlanningCancelled], tuple[str]]:
        return type(self), (self.reason,)  # pickles (to another process) with its own reason


class ServeError(ArcEditorError):
    """``serve`` cannot start as asked: the address cannot be bound, or an option is malformed."""


class ViserGuardError(ArcEditorError):
    """The installed viser no longer has the handshake the Origin/Host guard hooks into.

    Raised rather than serving unguarded: the message names the viser version and what changed.
    """


class WorkspacePathError(ArcEditorError):
    """A path typed into the GUI cannot be used (empty, malformed, or a symlink loop)."""


class PathOutsideWorkspaceError(WorkspacePathError):
    """A path typed into the GUI resolves outside the workspace directory."""
