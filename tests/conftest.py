"""Fixtures shared by the UI tests (a module's own fixture of the same name takes precedence)."""

from __future__ import annotations

from collections.abc import Iterator

import pytest
from editor_fixtures import make_controller

from arc_editor.ui.controller import EditorController


@pytest.fixture
def controller() -> Iterator[EditorController]:
    ctl = make_controller()
    yield ctl
    ctl.close()
