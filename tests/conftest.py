"""Fixtures shared by the tests (a module's own fixture of the same name takes precedence).

Helpers that tests call directly live in modules beside this one (``tests/`` is on ``sys.path``):
``real_data.require_data`` (skip without the real data) and ``finite_differences``.
"""

from __future__ import annotations

from collections.abc import Iterator

import pytest
from editor_fixtures import make_controller

from arc_editor.robot import Sawyer
from arc_editor.ui.controller import EditorController


@pytest.fixture(scope="session")
def robot() -> Sawyer:
    """One Sawyer for the whole run: building its MuJoCo model and meshes is the slow part, and
    tests only read it (its per-scene collision worlds are cached by scene identity)."""
    return Sawyer()


@pytest.fixture
def controller() -> Iterator[EditorController]:
    ctl = make_controller()
    yield ctl
    ctl.close()
