"""``arc-editor serve``: open the editor in the browser."""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

from arc_editor.commands._argtypes import port, random_seed
from arc_editor.paths import DEFAULT_SCENE

if TYPE_CHECKING:
    from arc_editor.lfd.editing import SkillEditor
    from arc_editor.ui.app import EditorApp
    from arc_editor.ui.controller import EditorController
    from arc_editor.ui.guard import GuardedServer
    from arc_editor.ui.skill_controller import SkillController
    from arc_editor.workspace import Workspace

STALE_TEMP_AGE_S = 10.0
"""Temp files younger than this may belong to a write in progress (another editor); older ones
are what a killed write left."""


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    parser = subparsers.add_parser(
        "serve",
        help="start the editor (viser) and print its URL",
        description="Start the editor. With no arguments: the pouring scene and its built-in "
        "demonstrations. The server binds 127.0.0.1 unless --host says otherwise; if the port is "
        "taken, the next free one is used and printed.",
    )
    parser.add_argument("--scene", default=DEFAULT_SCENE, help="built-in scene name or path")
    parser.add_argument("--demos", nargs="+", metavar="FILE", help="demonstration files to open")
    parser.add_argument("--skill", metavar="SKILL", help="a skill.json to edit")
    parser.add_argument(
        "--constraints", metavar="FILE", help="build a skill from --demos with this constraint set"
    )
    parser.add_argument(
        "--session",
        metavar="FILE",
        help="session file: resumed if it exists, and every edit is autosaved there",
    )
    parser.add_argument(
        "--trajectory",
        metavar="FILE",
        help="preview a planned trajectory (written by `arc-editor plan -o FILE`) at start-up",
    )
    parser.add_argument(
        "--seed", type=random_seed, default=0, help="seed of the skill's reconstruction"
    )
    parser.add_argument("--host", default="127.0.0.1", help="address to bind (default 127.0.0.1)")
    parser.add_argument("--port", type=port, default=8080, help="port to try first (default 8080)")
    parser.add_argument(
        "--allow-origin",
        dest="allow_origins",
        action="append",
        default=[],
        metavar="ORIGIN",
        help="also accept the editor's websocket from pages of this origin, e.g. "
        "http://192.168.1.5:8080 (repeatable); by default only the served page's own origin",
    )
    parser.add_argument(
        "--token",
        metavar="TOKEN",
        help="access token every request must carry (as ?token= or the cookie the page sets); "
        "required, and random unless given, when --host is not a loopback address",
    )
    parser.add_argument(
        "--workspace",
        metavar="DIR",
        help="directory that paths typed into the GUI are confined to (default: the --session "
        "file's directory if given, else the current directory)",
    )
    return parser


def workspace_dir(args: argparse.Namespace) -> Path:
    """The directory GUI paths are confined to: --workspace, else --session's, else the cwd."""
    from arc_editor.errors import ServeError

    if args.workspace:
        root = Path(args.workspace)
    elif args.session:
        root = Path(args.session).parent
    else:
        root = Path.cwd()
    if not root.is_dir():
        raise ServeError(f"--workspace {root}: not a directory")
    return root.resolve()


def no_skill_note(args: argparse.Namespace, has_demos: bool) -> str:
    """The one line saying that the editor opens without a skill, and how to get one."""
    if not has_demos:
        return (
            "arc-editor: no skill is built: no demonstration loaded to learn one from (give "
            "--demos FILE... with --constraints FILE, or --skill FILE)"
        )
    return (
        "arc-editor: no skill is built from these demonstrations (paths only: no keyframe "
        "ghosts, editing or planning): add --constraints FILE to build one on start, or "
        "--skill FILE to open one written by `arc-editor build -o`"
    )


def resume_session(skill: SkillController, session: str) -> None:
    """Open ``--session`` if it exists; every edit is autosaved there from now on."""
    if Path(session).exists():
        skill.load(session)
        print(f"resumed session {session}", flush=True)
    print(f"autosaving every edit to {session}", flush=True)


def learn_in_background(
    controller: EditorController, workspace: Workspace, args: argparse.Namespace
) -> None:
    """Say the skill will be learnt on a job worker while the editor already serves the scene
    (:mod:`arc_editor.ui.skill_learning`; started once the URL is printed); the session resumes
    once it is installed."""
    from arc_editor.errors import ArcEditorError, LfdError
    from arc_editor.workspace import open_skill_editor

    what = "the built-in demonstrations" if workspace.builtin_demos else "the demonstrations"

    def build(progress: Callable[[str, int, int], None]) -> SkillEditor:
        editor = open_skill_editor(
            workspace, constraints_path=args.constraints, seed=args.seed, progress=progress
        )
        if editor is None:  # skill_constraints said there would be one
            raise LfdError(no_skill_note(args, bool(workspace.demos)))
        return editor

    def installed(skill: SkillController) -> None:
        print("arc-editor: skill learnt", flush=True)
        if args.session:
            try:
                resume_session(skill, args.session)
            except (OSError, ArcEditorError) as exc:  # the GUI says so too (a notification)
                print(f"arc-editor: session not resumed: {exc}", file=sys.stderr, flush=True)
                raise

    print(f"arc-editor: learning the skill from {what} in the background", flush=True)
    controller.learn_skill(
        build, what=what, session_path=args.session, installed=installed, start=False
    )


def run(args: argparse.Namespace) -> int:
    from arc_editor.fileio import remove_stale_temp_files
    from arc_editor.ui.guard import normalize_origin, validate_token
    from arc_editor.ui.server import start_server

    # Malformed guard options or a missing workspace stop here, before the server starts.
    allow_origins = [normalize_origin(origin) for origin in args.allow_origins]
    if args.token is not None:
        validate_token(args.token)
    gui_workspace = workspace_dir(args)
    # a write killed mid-way leaves its temp file; the saved files themselves are intact
    for folder in {gui_workspace, *([Path(args.session).resolve().parent] if args.session else [])}:
        for stale in remove_stale_temp_files(folder, older_than_s=STALE_TEMP_AGE_S):
            print(f"removed the temp file of an interrupted write: {stale}", file=sys.stderr)
    # The server answers first: a page opened now gets the scene and the GUI as they are added
    # (a bad scene, demonstration or option below still stops serve, with its error).
    guarded = start_server(args.host, args.port, allow_origins=allow_origins, token=args.token)
    print(f"ARC Editor serving at {guarded.url}", flush=True)
    try:
        app = open_editor(args, guarded, gui_workspace)
    except BaseException:
        guarded.server.stop()
        raise
    if app.controller.learning is not None:
        app.controller.learning.start()
    try:
        while True:
            time.sleep(3600)
    except KeyboardInterrupt:
        pass
    finally:
        app.stop()
    return 0


def open_editor(args: argparse.Namespace, guarded: GuardedServer, gui_workspace: Path) -> EditorApp:
    """Load the scene, its demonstrations and (unless it is learnt in the background) the skill
    into the running server."""
    from arc_editor.constraints import ConstraintSet
    from arc_editor.errors import ArcEditorError
    from arc_editor.ui.app import EditorApp
    from arc_editor.ui.controller import EditorController
    from arc_editor.workspace import (
        open_skill_editor,
        open_workspace,
        skill_constraints,
        task_constraints,
    )

    workspace = open_workspace(args.scene, args.demos)
    for error in workspace.load_errors:
        print(f"arc-editor: skipped demonstration: {error}", file=sys.stderr)
    if args.constraints and args.skill is None:
        from arc_editor.commands._lfd_inputs import check_constraint_ids

        check_constraint_ids(
            ConstraintSet.load(args.constraints),
            workspace.demos,
            args.demos or [],
            args.constraints,
            cairo_config=False,
        )
    # Learnt in the background (the editor answers with the scene at once) unless --trajectory
    # needs the skill at start: a bad trajectory file must stop serve here, named.
    constraints_path = (
        skill_constraints(workspace, args.constraints) if args.skill is None else None
    )
    learn_later = constraints_path is not None and not args.trajectory
    editor = (
        None
        if learn_later
        else open_skill_editor(
            workspace, skill_path=args.skill, constraints_path=args.constraints, seed=args.seed
        )
    )
    if editor is None and not learn_later:
        print(no_skill_note(args, bool(workspace.demos)), file=sys.stderr)
    scene_constraints = task_constraints(workspace.scene.name)
    demo_dir = (
        Path(args.session).parent / "demos" if args.session else Path.cwd() / "arc-editor-demos"
    )
    controller = EditorController(
        workspace.robot,
        workspace.scene,
        workspace.demos,
        skill_editor=editor,
        session_path=args.session,
        # Teleop annotates with the skill's own constraints when there is a skill, so a kept
        # demonstration can be learnt from at once; otherwise with the task's constraint set.
        teleop_constraints=(
            editor.draft.constraints
            if editor is not None
            else ConstraintSet.load(constraints_path)
            if constraints_path is not None
            else ConstraintSet.load(scene_constraints)
            if scene_constraints.exists()
            else ConstraintSet()
        ),
        demo_dir=demo_dir,
        demo_origin="built-in" if workspace.builtin_demos else "imported",
    )
    if controller.skill is not None and args.session:
        resume_session(controller.skill, args.session)
    if args.trajectory:
        if controller.skill is None:
            raise ArcEditorError(
                "--trajectory needs a skill to preview it with: add --skill SKILL (the one it "
                "was planned from) or --demos FILE... --constraints FILE"
            )
        controller.skill.preview.open_trajectory(args.trajectory)  # a bad file stops here, named
        print(f"previewing trajectory {args.trajectory}")
    if learn_later:
        learn_in_background(controller, workspace, args)
    return EditorApp(controller, workspace=gui_workspace, guarded=guarded)
