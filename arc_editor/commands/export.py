"""``arc-editor export lerobot|robomimic``: demonstrations, sessions, a skill or a plan as datasets.

``lerobot ... -o DIR`` writes a LeRobot v3.0 dataset resampled to ``--fps``; ``robomimic ... -o
FILE.hdf5`` a robomimic HDF5 file with the native frames. Inputs are demonstration files,
directories of them and session files; ``--from-skill`` / ``--from-trajectory`` add one episode
each. Constraint names come from ``--constraints`` / ``--cairo-config``, the sessions' and the
skill's constraint sets, or the cairo-lfd ``config.json`` found beside the demonstrations.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from arc_editor.commands._argtypes import bounded_float, positive_float, random_seed
from arc_editor.commands._output import print_json
from arc_editor.commands._progress import Progress

FORMATS = ("lerobot", "robomimic")


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    parser = subparsers.add_parser(
        "export",
        help="export demonstrations as a LeRobot v3.0 dataset or a robomimic HDF5 file",
        description="Export demonstrations (files, directories, session files), a skill's "
        "reconstruction (--from-skill) or a planned trajectory (--from-trajectory) as a "
        "LeRobot v3.0 dataset (resampled to --fps: joints linear, orientation slerp, "
        "constraints nearest) or a robomimic HDF5 file (native frames and time stamps). "
        "Quaternions are written x, y, z, w in both. Needs pip install 'arc-editor[export]'.",
    )
    parser.add_argument("format", choices=FORMATS, help="lerobot (a directory) or robomimic")
    parser.add_argument(
        "inputs", nargs="*", metavar="DEMO|DIR|SESSION", help="demonstrations or session files"
    )
    parser.add_argument(
        "-o", "--output", required=True, help="dataset directory (lerobot) or .hdf5 file"
    )
    parser.add_argument(
        "--fps",
        type=bounded_float(0.0, 10_000.0, low_open=True, unit="frames/s"),
        default=20.0,
        help="LeRobot frame rate the recordings are resampled to (default 20)",
    )
    parser.add_argument("--task", help="task text of every episode (LeRobot tasks)")
    parser.add_argument("--constraints", help="constraint set naming the constraint ids")
    parser.add_argument("--cairo-config", help="cairo-lfd config.json[.gz] naming the ids")
    parser.add_argument("--from-skill", metavar="SKILL", help="add a reconstruction of SKILL")
    parser.add_argument(
        "--seed", type=random_seed, default=None, help="reconstruction seed (default the skill's)"
    )
    parser.add_argument(
        "--from-trajectory", metavar="FILE", help="add a trajectory written by `plan -o`"
    )
    parser.add_argument(
        "--joint-speed",
        type=positive_float,
        default=0.5,
        help="rad/s of the fastest joint when timing a skill or trajectory path (default 0.5)",
    )
    parser.add_argument("--overwrite", action="store_true", help="replace an existing output")
    parser.add_argument("--json", action="store_true", help="print a summary as JSON")
    return parser


def _named_constraints(args: argparse.Namespace) -> Any:
    """The constraint set named on the command line, else a cairo config beside the demos."""
    from arc_editor.commands._lfd_inputs import find_cairo_config, load_constraints
    from arc_editor.constraints import load_cairo_config

    given = load_constraints(args)
    if len(given) == 0 and args.inputs:
        config = find_cairo_config(args.inputs)
        if config is not None:
            given = load_cairo_config(config)
    return given


def run(args: argparse.Namespace) -> int:
    from arc_editor.errors import ArcEditorError
    from arc_editor.export.episodes import (
        Collected,
        check_robot,
        collect,
        constraint_ids,
        skill_episode,
        trajectory_episode,
    )
    from arc_editor.robot import Sawyer

    if not args.inputs and not args.from_skill and not args.from_trajectory:
        raise ArcEditorError(
            "nothing to export: give demonstration files, directories or sessions, "
            "--from-skill SKILL or --from-trajectory FILE"
        )
    robot = Sawyer()
    with Progress(quiet=args.json) as progress:
        collected = collect(args.inputs, robot, progress=progress) if args.inputs else Collected()
        if args.from_skill:
            episode, constraints = skill_episode(
                args.from_skill, robot, seed=args.seed, joint_speed=args.joint_speed
            )
            collected.episodes.append(episode)
            collected.constraint_sets.append(constraints)
        if args.from_trajectory:
            collected.episodes.append(
                trajectory_episode(args.from_trajectory, robot, joint_speed=args.joint_speed)
            )
        check_robot(collected.episodes)
        names = collected.names(_named_constraints(args))
        if args.format == "lerobot":
            from arc_editor.export.lerobot import write_lerobot

            result = write_lerobot(
                collected.episodes,
                args.output,
                fps=args.fps,
                names=names,
                task=args.task,
                overwrite=args.overwrite,
                progress=progress,
            )
            summary = {
                "format": "LeRobot v3.0",
                "output": str(result.root),
                "episodes": result.episodes,
                "frames": result.frames,
                "fps": args.fps,
                "data_files": result.data_files,
            }
        else:
            from arc_editor.export.robomimic import FORMAT, write_robomimic

            written = write_robomimic(
                collected.episodes,
                args.output,
                names=names,
                overwrite=args.overwrite,
                progress=progress,
            )
            summary = {
                "format": FORMAT,
                "output": str(written.path),
                "episodes": written.demos,
                "frames": written.samples,
            }
    applied = constraint_ids(collected.episodes, names)
    summary["constraints"] = {cid: names.get(cid, "") for cid in applied}
    summary["sources"] = [
        {"name": e.name, "origin": e.origin, "source": e.source, "frames": e.demo.n_frames}
        for e in collected.episodes
    ]
    # a word id ("upright") names itself; a cairo-lfd number ("2") says nothing without its set
    unnamed = [cid for cid in applied if not names.get(cid) and cid.isdigit()]
    if unnamed:
        print(
            f"arc-editor: warning: numeric constraint ids {', '.join(unnamed)} have no name (give "
            "--constraints or --cairo-config to name them); they are exported by id",
            file=sys.stderr,
        )
    if args.json:
        print_json(summary)
    else:
        rate = f" at {args.fps:g} fps" if args.format == "lerobot" else " (native frames)"
        print(
            f"wrote {summary['format']} {summary['output']}: {summary['episodes']} episodes, "
            f"{summary['frames']} frames{rate}"
        )
    return 0
