"""The scripts in ``examples/`` run from the repository root and print what they promise.

Each runs as a newcomer would run it (``python examples/NN_name.py``, in a subprocess, headless);
one printed figure per script is checked, so an API change that breaks an example fails here.
"""

from __future__ import annotations

import re
import subprocess
import sys

import pytest

from arc_editor.paths import PROJECT_ROOT

EXAMPLES = PROJECT_ROOT / "examples"

# Script → a line its output must contain (a regular expression matched with re.search).
EXPECTED = {
    "01_learn_a_skill.py": r"^keyframes: 15 \(13 active\)$",
    "02_edit_a_constraint.py": r"^rebuild: installed \(rebuilt \(\d+ keyframes relearnt\)\)",
    "03_plan_a_skill.py": r"^path length: \d+\.\d{3} m ",
    "04_teleop_headless.py": r"^frames recorded: \d+ at 20 Hz",
}


def test_every_example_is_checked() -> None:
    assert sorted(p.name for p in EXAMPLES.glob("[0-9][0-9]_*.py")) == sorted(EXPECTED)


@pytest.mark.parametrize("script", sorted(EXPECTED))
def test_example_runs(script: str) -> None:
    done = subprocess.run(
        [sys.executable, str(EXAMPLES / script)],
        cwd=PROJECT_ROOT,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    assert re.search(EXPECTED[script], done.stdout, re.MULTILINE), done.stdout
