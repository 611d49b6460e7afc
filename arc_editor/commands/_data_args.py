"""Where a command's real data is: an option's directory, else ``$ARC_EDITOR_DATA``, with errors
that name both ways of pointing at it (and ``arc-editor data list`` to see what is there)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from arc_editor.demos.datasets import Task


def data_directory(
    given: str | None,
    option: str,
    *parts: str,
    alternatives: tuple[str, ...] = (),
    task: str | None = None,
) -> Path:
    """``given`` (the value of ``option``), else ``$ARC_EDITOR_DATA/<parts>``; stops, naming
    both ways of pointing at the data (and the ``alternatives`` options), when that is not a
    directory."""
    from arc_editor.errors import ArcEditorError, DataDirectoryError
    from arc_editor.paths import DATA_ENV, data_dir

    if given:
        if not Path(given).is_dir():
            raise ArcEditorError(f"{option} {given}: not a directory")
        return Path(given)
    try:
        path = data_dir().joinpath(*parts)
    except DataDirectoryError:
        raise DataDirectoryError(
            f"no data directory configured (ARC Editor is installed, so there is no default "
            f"beside a checkout): set ${DATA_ENV} to the shared data directory, the one holding "
            f"{'/'.join(parts) or 'cairo_lfd'}/ (or a clone of cairo-lfd / cairo_2d_sim"
            f"{' with ' + task if task else ''}), or give {option} DIR"
        ) from None
    if not path.is_dir():
        raise ArcEditorError(
            f"no data at {path} ({_data_env()}): set $ARC_EDITOR_DATA to the shared data "
            f"directory or a clone of cairo-lfd / cairo_2d_sim, or give "
            + " or ".join(f"{o} DIR" for o in (option, *alternatives))
        )
    return path


def _data_env() -> str:
    from arc_editor.paths import DATA_ENV

    configured = os.environ.get(DATA_ENV)
    return f"${DATA_ENV} is {configured}" if configured else f"${DATA_ENV} is not set"


def data_task(
    given: str | None, option: str, task: str, alternatives: tuple[str, ...] = ()
) -> Task:
    """Task ``task`` of the data directory ``given`` (our layout, a clone of cairo-lfd /
    cairo_2d_sim, or the task's own folder), else of ``$ARC_EDITOR_DATA``; stops, naming both
    ways of pointing at the data, when it is not there."""
    from arc_editor.demos.datasets import find_task
    from arc_editor.errors import ArcEditorError, DemonstrationError

    root = data_directory(given, option, alternatives=alternatives, task=task)
    try:
        return find_task(root, task)
    except DemonstrationError as exc:
        where = f"{option} {given}" if given else _data_env()
        raise ArcEditorError(
            f"{exc} ({where}); `arc-editor data list {root}` shows what is there"
        ) from exc
