"""A session survives a ``kill -9`` at every write step of a Send (issue 10, item 4).

Before, a kill between the arrays rename and the skill-file rename left a session that no
longer resumed (``…skill.npz does not match its skill file``) although every acknowledged edit
was in the session file. The child process (``tests/crash_child.py``) kills a forked writer at
each fsync, rename and unlink; every resulting folder must resume with the acknowledged edit.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from editor_fixtures import make_controller

from arc_editor.fileio import remove_stale_temp_files
from arc_editor.lfd.session import read_session

CHILD = Path(__file__).with_name("crash_child.py")


@pytest.mark.slow
def test_a_kill_at_any_write_step_of_a_send_resumes(tmp_path: Path) -> None:
    session = tmp_path / "work" / "session.json"
    ctl = make_controller(session=session)
    try:
        ctl.skill.add_constraint("over_under")  # a saved session to start from
    finally:
        ctl.close()
    before_model = read_session(session).model
    out = tmp_path / "kills"
    out.mkdir()
    run = subprocess.run(
        [sys.executable, str(CHILD), str(session), str(out)],
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
    )
    assert run.returncode == 0, run.stderr[-3000:]
    report = json.loads(run.stdout.strip().splitlines()[-1])
    cid, steps = report["constraint"], report["steps"]
    assert {"fsync", "replace", "unlink"} <= set(steps), steps
    outcomes = []
    for folder in map(Path, report["folders"]):
        remove_stale_temp_files(folder)
        assert not list(folder.glob(".*.tmp")), folder
        model, draft, *_ = read_session(folder / session.name)  # resumes, whatever the instant
        assert cid in draft.constraints, folder  # the acknowledged edit is never lost
        assert 6 in draft.assignments and cid in draft.assignments[6]
        rebuilt = cid in model.keyframe(6).constraint_ids
        if not rebuilt:
            assert model.constraints == before_model.constraints
        outcomes.append(rebuilt)
    # both sides of the commit point were hit: the old model before the rename, the new after
    assert outcomes[0] is False and outcomes[-1] is True, outcomes
