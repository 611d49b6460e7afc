"""Where the shipped files (scenes, constraint sets, built-in demonstrations) and the real data are.

The only module that locates files from the package's own position; everything else asks here.

Shipped files live at the top of the repository (``scenes/``, ``constraints/``), the layout users
know, and the wheel carries the same trees as the resource packages ``arc_editor.resources.scenes``
and ``arc_editor.resources.constraints`` (``setup.py`` maps them). Two cases:

* **source checkout** (an editable install, ``PYTHONPATH=checkout``): the package's parent holds
  ``pyproject.toml`` and ``scenes/``; the checkout's own directories are used, so an edit to a
  scene is seen at once and a worktree reads its own files, not those of whichever checkout an
  editable finder points at;
* **installed** (``pip install .`` or a wheel): ``importlib.resources`` gives the installed copy.

The real demonstrations are never shipped: :func:`data_dir` finds them.
"""

from __future__ import annotations

import atexit
import os
from contextlib import ExitStack
from functools import cache
from importlib.resources import as_file, files
from pathlib import Path
from typing import Literal

from arc_editor.errors import DataDirectoryError

DATA_ENV = "ARC_EDITOR_DATA"
RESOURCES = "arc_editor.resources"
"""The package whose sub-directories ``scenes`` and ``constraints`` are the shipped trees."""
Shipped = Literal["scenes", "constraints"]

_PACKAGE_DIR = Path(__file__).resolve().parent


def _find_source_checkout() -> Path | None:
    """The checkout this package runs from, or ``None`` when it is installed (site-packages)."""
    root = _PACKAGE_DIR.parent
    pyproject = root / "pyproject.toml"
    if not (pyproject.is_file() and (root / "scenes").is_dir()):
        return None
    try:
        text = pyproject.read_text(encoding="utf-8")
    except OSError:
        return None
    return root if 'name = "arc-editor"' in text else None


SOURCE_CHECKOUT: Path | None = _find_source_checkout()
"""The repository when running from a source checkout, else ``None``."""

PROJECT_ROOT: Path | None = SOURCE_CHECKOUT
"""Kept for the tests, benchmarks and examples, which run from a checkout (``None`` otherwise)."""

_extracted = ExitStack()
atexit.register(_extracted.close)


def shipped_dir(name: Shipped) -> Path:
    """The real directory of a shipped tree (``"scenes"`` or ``"constraints"``).

    Installed, ``as_file`` gives the resource directory itself (pip installs unzipped); the
    context stays open until exit so a path handed to MuJoCo or trimesh stays valid.
    """
    if SOURCE_CHECKOUT is not None:
        return SOURCE_CHECKOUT / name
    return _installed_dir(name)


@cache
def _installed_dir(name: Shipped) -> Path:
    return Path(_extracted.enter_context(as_file(files(RESOURCES).joinpath(name))))


SCENES_DIR: Path = shipped_dir("scenes")
DEFAULT_SCENE = "pouring"
"""The scene commands open when given none (here so a command's parser needs nothing heavy)."""
"""Built-in scenes (``<name>.json``), their demonstrations (``<name>_demos/``), tong paths
(``tong/``) and any mesh files they name."""
CONSTRAINTS_DIR: Path = shipped_dir("constraints")
"""Built-in constraint sets: ``<scene>.json`` (the task's) and ``<scene>_builtin.json``."""


def data_dir() -> Path:
    """The real data: ``$ARC_EDITOR_DATA`` if set, else ``../shared/data`` beside a source checkout.

    Installed, with the variable unset, there is no default: raises
    :class:`~arc_editor.errors.DataDirectoryError` naming the two fixes. Called only where data is
    needed (never at import), so commands that do not read the real data work anywhere.
    """
    configured = os.environ.get(DATA_ENV)
    if configured:
        return Path(configured).expanduser().resolve()
    if SOURCE_CHECKOUT is not None:
        return (SOURCE_CHECKOUT.parent / "shared" / "data").resolve()
    raise DataDirectoryError(
        f"no data directory configured: ARC Editor is installed (not run from a source "
        f"checkout), so there is no default; pass --data DIR or set ${DATA_ENV} to the shared "
        f"data directory (the one holding cairo_lfd/)"
    )
