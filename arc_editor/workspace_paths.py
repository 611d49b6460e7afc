"""Keep paths typed into the GUI inside the workspace directory.

The editor's Save/Load/trajectory fields take a path from whoever drives the page. Without a
fence, that person could overwrite any file the server's user can write (``../../.bashrc``).
:func:`confine` is the fence: the GUI handlers pass every typed path through it.
"""

from __future__ import annotations

from pathlib import Path

from arc_editor.errors import PathOutsideWorkspaceError, WorkspacePathError


def confine(typed: str, root: Path) -> Path:
    """The absolute, symlink-resolved path that ``typed`` names inside ``root``.

    Relative paths are taken relative to ``root``; absolute paths are accepted when they lie in
    ``root``. ``~`` is not expanded (it is an ordinary name here), so the GUI cannot reach the home
    directory by it. Symlinks are resolved, dangling ones included, so a link inside ``root`` that
    points out of it is refused. Nothing is created on disk.

    Raises:
        PathOutsideWorkspaceError: the resolved path is not ``root`` or below it.
        WorkspacePathError: ``typed`` is empty, contains a NUL byte, or runs into a symlink loop.
    """
    text = typed.strip()
    if not text:
        raise WorkspacePathError("no path given: type a file name inside the workspace")
    if "\x00" in text:
        raise WorkspacePathError(f"{typed!r}: a path cannot contain a NUL character")
    try:
        base = Path(root).resolve()
        resolved = (base / text).resolve()
    except (OSError, RuntimeError) as error:  # RuntimeError: a symlink loop on Python 3.11/3.12
        raise WorkspacePathError(f"{typed!r}: cannot be resolved: {error}") from error
    if not resolved.is_relative_to(base):
        raise PathOutsideWorkspaceError(
            f"{typed!r} resolves to {resolved}, outside the workspace {base}; "
            "choose a path inside the workspace (serve --workspace DIR sets it)"
        )
    return resolved
