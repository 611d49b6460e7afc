"""Child process of ``test_session_crash.py``: a Send's session write, killed at every step.

``python tests/crash_child.py SESSION OUT_DIR`` loads SESSION, makes one acknowledged edit
(autosaved, as the editor does at once), rebuilds the model (Send to Robot), then for every write
step k of the Send's autosave forks a process that copies the session folder, writes the new
session into the copy and SIGKILLs itself at step k (a write step: an fsync, a rename or an
unlink). Prints JSON: the edit's id, the number of steps and the folder of each kill.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import sys
from pathlib import Path

from arc_editor.lfd.editing import SkillEditor
from arc_editor.lfd.model_job import run_model_job
from arc_editor.lfd.session import SessionWriter, load_session
from arc_editor.robot import Sawyer
from arc_editor.scene import load_scene

STEPS = ("fsync", "replace", "unlink")


def patch_steps(kill_at: int | None) -> list[str]:
    """Count (and at ``kill_at``, die at) every write step; returns the names seen."""
    seen: list[str] = []
    for name in STEPS:
        original = getattr(os, name)

        def step(*args: object, _name: str = name, _original: object = original) -> object:
            seen.append(_name)
            if kill_at is not None and len(seen) == kill_at:
                os.kill(os.getpid(), signal.SIGKILL)
            return _original(*args)  # type: ignore[operator]

        setattr(os, name, step)
    return seen


def main() -> None:
    session, out = Path(sys.argv[1]), Path(sys.argv[2])
    robot, scene = Sawyer(), load_scene("pouring")
    loaded = load_session(session, robot, scene)
    editor = SkillEditor(loaded.model, robot, scene, reconstruction=loaded.reconstruction)
    editor.install(loaded.model, loaded.reconstruction, loaded.draft)
    cid = editor.add_constraint("height", near=6)
    # the plane just below the waypoint, so relearning rejects some samples: new arrays
    waypoint_z = float(editor.waypoint_pose(6)[0][2])
    editor.replace_constraint(
        editor.draft.constraints[cid].with_params(reference_height=waypoint_z - 0.005)
    )
    editor.apply_constraint(cid, 6)
    SessionWriter().save(session, editor.model, editor.draft)  # the acknowledged edit
    outcome = run_model_job(editor.begin_rebuild())
    assert editor.finish(outcome) == "installed", outcome.error

    def send_write(folder: Path, kill_at: int | None) -> list[str]:
        shutil.copytree(session.parent, folder)
        seen = patch_steps(kill_at)
        SessionWriter().save(folder / session.name, editor.model, editor.draft)
        return seen

    pid = os.fork()
    if pid == 0:  # the dry run counts the steps
        steps = send_write(out / "dry", None)
        (out / "steps.json").write_text(json.dumps(steps))
        os._exit(0)
    os.waitpid(pid, 0)
    steps = json.loads((out / "steps.json").read_text())
    folders = []
    for k in range(1, len(steps) + 1):
        folder = out / f"kill_{k:02d}_{steps[k - 1]}"
        pid = os.fork()
        if pid == 0:
            send_write(folder, k)
            os._exit(3)  # not killed: a step went missing
        _, status = os.waitpid(pid, 0)
        assert os.WIFSIGNALED(status) and os.WTERMSIG(status) == signal.SIGKILL, status
        folders.append(str(folder))
    print(json.dumps({"constraint": cid, "steps": steps, "folders": folders}))


if __name__ == "__main__":
    main()
