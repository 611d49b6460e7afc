"""Skip, with the reason, a test whose real demonstrations are not on this machine.

The real data is not in the repository: it is read from ``$ARC_EDITOR_DATA`` (default
``../shared/data`` beside the checkout, see :func:`arc_editor.paths.data_dir`).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from arc_editor.errors import DataDirectoryError
from arc_editor.paths import data_dir


def require_data(*parts: str, what: str = "real data") -> Path:
    """The path ``parts`` under the real data, or skip the calling test when it does not exist."""
    try:
        path = data_dir().joinpath(*parts)
    except DataDirectoryError as exc:  # installed, no $ARC_EDITOR_DATA: nowhere to look
        pytest.skip(f"{what}: {exc}")
    if not path.exists():
        pytest.skip(f"{what} not found at {path} (set $ARC_EDITOR_DATA)")
    return path
