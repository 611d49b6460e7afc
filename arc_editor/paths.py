"""Where the project's own files (scenes, constraint sets) and the shared real data live."""

from __future__ import annotations

import os
from pathlib import Path

PROJECT_ROOT = Path(__file__).resolve().parent.parent
"""The checkout (the package is installed editable, so scenes/ and constraints/ sit beside it)."""

SCENES_DIR = PROJECT_ROOT / "scenes"
CONSTRAINTS_DIR = PROJECT_ROOT / "constraints"
DATA_ENV = "ARC_EDITOR_DATA"


def data_dir() -> Path:
    """The real data: ``$ARC_EDITOR_DATA``, else ``shared/data`` beside the checkout."""
    configured = os.environ.get(DATA_ENV)
    if configured:
        return Path(configured).expanduser().resolve()
    return (PROJECT_ROOT.parent / "shared" / "data").resolve()
