"""Where the real demonstrations are on disk: our data layout, or the CAIRO lab's clones as is.

The lab published its recordings in two public repositories (MIT, CAIRO lab): ``cairo-lfd``
(Sawyer, under ``lfd_experiments/experiment_data/``) and ``cairo_2d_sim`` (the 2D agent, under
``data/experiments/``). Users have those clones; the project's shared data is the same files
gzipped in a flatter layout. :func:`scan_data` recognises both, so every reader resolves a task
(``cup_pour_repair``, ``ipd_pouring`` …) here instead of joining hard-coded folder names:

=================  ==========================================  =================================
task               our layout (``DIR/…``)                        a cairo-lfd / cairo_2d_sim clone
=================  ==========================================  =================================
cup_pour_repair    ``cairo_lfd/cup_pour_repair/{poor,good,       ``cc_lfd/cup_pour_repair/repairs/
                   constrained}/``                               */raw/`` (role by file name)
place_atop_repair  ``cairo_lfd/place_atop_repair/…``             ``cc_lfd/place_atop_repair/…``
transfer_learning  ``cairo_lfd/transfer_learning/<group>/``      ``cc_lfd/transfer_learning/*/raw/``
ipd_pouring        ``cairo_lfd/ipd_pouring/participant_*/``      ``ipdrelax/pouring/participant_*/
                                                                 raw/``
cairo_2d_sim       ``cairo_2d_sim/participant_*/{input,gold}/``  ``data/experiments/participant_*/
                                                                 {input,gold}/``
=================  ==========================================  =================================

A task's constraints are its ``config.json[.gz]`` (``transfer_learning``: ``*_config.json``).
In a clone's repair folders the same recording is copied into every ``NN_repairs/raw/`` (same
bytes), so roles come from the file name (``poor_*`` → poor, ``constrained_*`` → constrained,
other → good) and :meth:`Task.files` keeps one file per name. Files that are not demonstrations
(bad JSON, other shapes, serialisations, keyframe-labelled copies in ``labeled/``) are listed in
:attr:`DataLayout.ignored` with the reason, never raised.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import NamedTuple

from arc_editor.demos._checks import demo_name, describe
from arc_editor.demos.io import DEMO_SUFFIXES, detect_format, natural_key, natural_sort
from arc_editor.errors import DemonstrationError, InputFileError
from arc_editor.fileio import read_json

OURS = "arc-editor"
CAIRO_LFD_CLONE = "cairo-lfd clone"
CAIRO_2D_CLONE = "cairo_2d_sim clone"
SAWYER = "sawyer"
AGENT2D = "agent2d"
ROLES: tuple[str, ...] = ("demos", "poor", "constrained", "good", "gold")
"""What a demonstration file is for: a task's plain recordings, or a repair or A2S role."""
REPAIR_ROLES: frozenset[str] = frozenset({"poor", "constrained", "good"})
CLONE_EXPERIMENTS = Path("lfd_experiments") / "experiment_data"
CLONE_2D_EXPERIMENTS = Path("data") / "experiments"
CLONE_TASKS: dict[str, str] = {
    "cc_lfd/cup_pour_repair": "cup_pour_repair",
    "cc_lfd/place_atop_repair": "place_atop_repair",
    "cc_lfd/transfer_learning": "transfer_learning",
    "ipdrelax/pouring": "ipd_pouring",
}
"""The published cairo-lfd experiment folders read here, and the task each one is."""
ALIASES: dict[str, str] = {"pouring": "ipd_pouring", "ipdrelax/pouring": "ipd_pouring"}
_PARTICIPANT = re.compile(r"participant_\d+$")
_ROLE_FOLDERS = {"poor": "poor", "constrained": "constrained", "good": "good", "gold": "gold"}
_ROLE_FOLDERS |= {"gold_example": "gold", "input": "demos"}


class DemoGroup(NamedTuple):
    """The demonstration files of one folder that share a role (and a participant)."""

    name: str
    """Path of the group below its task, without ``raw/`` (``participant_1``, ``poor``)."""
    participant: str | None
    role: str
    directory: Path
    files: tuple[Path, ...]


class Ignored(NamedTuple):
    """A file or folder met while scanning that is not read, and why."""

    path: Path
    reason: str


class Task(NamedTuple):
    """One experiment's files, wherever they were found."""

    name: str
    kind: str
    """:data:`SAWYER` (cairo-lfd recordings) or :data:`AGENT2D` (cairo_2d_sim)."""
    layout: str
    directory: Path
    configs: tuple[Path, ...]
    groups: tuple[DemoGroup, ...]

    @property
    def config(self) -> Path | None:
        """The task's constraint config (the first one), or ``None``."""
        return self.configs[0] if self.configs else None

    @property
    def participants(self) -> tuple[str, ...]:
        """The participants with demonstrations, naturally sorted."""
        return tuple(natural_sort({g.participant for g in self.groups if g.participant}))

    def files(self, role: str | None = None, participant: str | None = None) -> tuple[Path, ...]:
        """Demonstration files of ``role`` (any) and ``participant`` (any), in natural order of
        group then file name (``raw_demonstration9`` before ``10``).

        A repair role (:data:`REPAIR_ROLES`) keeps one file per name: a clone copies each
        recording into every ``NN_repairs/raw/``, and groups are visited in natural order of
        their names, so the first copy wins (all copies are the same bytes).
        """
        seen: dict[tuple[str | None, str], Path] = {}
        for group in sorted(self.groups, key=lambda g: natural_key(g.name)):
            if role is not None and group.role != role:
                continue
            if participant is not None and group.participant != participant:
                continue
            # repair roles are copied between folders; other groups are separate recordings
            owner = group.participant or "" if group.role in REPAIR_ROLES else group.name
            for path in group.files:
                seen.setdefault((owner, demo_name(path)), path)
        order = sorted(seen, key=lambda key: (natural_key(key[0]), natural_key(key[1])))
        return tuple(seen[key] for key in order)

    def participant_dirs(self) -> tuple[Path, ...]:
        """Per participant, the folder holding its groups (``participant_1``), naturally sorted."""
        found = {_participant_dir(g.directory) for g in self.groups if g.participant}
        return tuple(natural_sort(found))


class DataLayout(NamedTuple):
    """What :func:`scan_data` found under ``root``."""

    root: Path
    layouts: tuple[str, ...]
    tasks: tuple[Task, ...]
    ignored: tuple[Ignored, ...]

    def task(self, name: str) -> Task:
        """The task called ``name`` (or an alias: ``pouring``); an error lists the ones found."""
        wanted = ALIASES.get(name, name)
        for task in self.tasks:
            if task.name == wanted:
                return task
        found = ", ".join(t.name for t in self.tasks) or "none"
        raise DemonstrationError(
            self.root,
            "",
            f"a data directory with the task {wanted!r}: our layout (cairo_lfd/{wanted}/, "
            f"cairo_2d_sim/) or a clone of cairo-lfd / cairo_2d_sim (tasks found: {found})",
        )


def _participant_dir(directory: Path) -> Path:
    """``participant_1`` for ``participant_1``, ``participant_1/raw`` or ``participant_1/input``."""
    for folder in (directory, *directory.parents):
        if _PARTICIPANT.match(folder.name):
            return folder
    return directory


def _is_json(path: Path) -> bool:
    return path.is_file() and path.name.endswith(DEMO_SUFFIXES)


def _is_config(path: Path) -> bool:
    stem = demo_name(path)
    return stem == "config" or stem.endswith("_config")


def _subdirs(directory: Path) -> list[Path]:
    return natural_sort(p for p in directory.iterdir() if p.is_dir() and not p.name.startswith("."))


class _Scan:
    """One scan's results as they accumulate, and the file checks that decide them."""

    def __init__(self, check: bool) -> None:
        self.check = check
        self.layouts: list[str] = []
        self.tasks: list[Task] = []
        self.ignored: list[Ignored] = []

    def ignore(self, path: Path, reason: str) -> None:
        self.ignored.append(Ignored(path, reason))

    def demo_files(self, directory: Path, kind: str) -> list[Path]:
        """The demonstrations of ``directory`` (not recursive); the other JSON is ignored."""
        kept = []
        for path in natural_sort(p for p in directory.iterdir() if _is_json(p)):
            if _is_config(path):
                continue  # a task's config is read by configs(), not as a demonstration
            reason = self._not_a_demo(path, kind) if self.check else None
            if reason:
                self.ignore(path, reason)
            else:
                kept.append(path)
        return kept

    def _not_a_demo(self, path: Path, kind: str) -> str | None:
        try:
            payload = read_json(path, error=DemonstrationError)
        except InputFileError as exc:
            return f"not readable JSON: {exc.expected}"
        found = detect_format(payload)
        wanted = ("cairo-2d-sim",) if kind == AGENT2D else ("cairo-lfd", "arc-editor")
        if found in wanted:
            return None
        what = "a cairo_2d_sim recording" if kind == AGENT2D else "a Sawyer demonstration"
        got = f"a {found} recording" if found else describe(payload)
        return f"not {what} (got {got})"

    def configs(self, directory: Path) -> tuple[Path, ...]:
        """The task's constraint configs; one not a JSON object of constraints is ignored."""
        kept = []
        for path in natural_sort(p for p in directory.iterdir() if _is_json(p) and _is_config(p)):
            try:
                payload = read_json(path, error=DemonstrationError) if self.check else {}
            except InputFileError as exc:
                self.ignore(path, f"config not readable JSON: {exc.expected}")
                continue
            if self.check and not (isinstance(payload, dict) and "constraints" in payload):
                self.ignore(path, f"not a cairo-lfd config (got {describe(payload)})")
                continue
            kept.append(path)
        return tuple(kept)

    def add(self, task: Task) -> None:
        other = next((t for t in self.tasks if t.name == task.name), None)
        if other is not None:
            self.ignore(task.directory, f"task {task.name} again (the one read: {other.directory})")
        elif task.groups:
            self.tasks.append(task)
        else:
            self.ignore(task.directory, f"task {task.name}: no demonstration files")


def _group(task: str, base: Path, directory: Path, files: Iterable[Path]) -> Iterator[DemoGroup]:
    """The groups of one folder's files: one per role (roles by folder, else by file name)."""
    relative = directory.relative_to(base)
    parts = [p for p in relative.parts if p != "raw"]
    name = "/".join(parts)
    folder = parts[-1] if parts else ""
    participant = next((p for p in parts if _PARTICIPANT.match(p)), None)
    by_role: dict[str, list[Path]] = {}
    for path in files:
        role = _ROLE_FOLDERS.get(folder)
        if role is None and task.endswith("_repair"):
            stem = path.name
            role = "poor" if stem.startswith("poor_") else "good"
            role = "constrained" if stem.startswith("constrained_") else role
        by_role.setdefault(role or "demos", []).append(path)
    for role, paths in by_role.items():
        yield DemoGroup(name, participant, role, directory, tuple(paths))


def _our_task(scan: _Scan, name: str, directory: Path, kind: str) -> Task:
    """A task folder of our layout: demos in it or in its sub-folders (``poor/``,
    ``participant_1/``, ``participant_1/input/``), its config in it."""
    groups: list[DemoGroup] = []
    folders = [directory, *_subdirs(directory)]
    folders += [d for sub in _subdirs(directory) for d in _subdirs(sub)]
    for folder in folders:
        files = scan.demo_files(folder, kind)
        groups.extend(_group(name, directory, folder, files))
    configs = scan.configs(directory)
    return Task(name, kind, OURS, directory, configs, tuple(groups))


def _clone_task(scan: _Scan, name: str, directory: Path) -> Task:
    """A published cairo-lfd experiment folder: demos in its ``raw/`` folders only."""
    groups: list[DemoGroup] = []
    for raw in natural_sort(p for p in directory.rglob("raw") if p.is_dir()):
        relative = raw.relative_to(directory).parts
        if name == "ipd_pouring" and not _PARTICIPANT.match(relative[0]):
            continue  # reported below with its top folder
        groups.extend(_group(name, directory, raw, scan.demo_files(raw, SAWYER)))
    for sub in _subdirs(directory):
        if name == "ipd_pouring" and not _PARTICIPANT.match(sub.name):
            scan.ignore(sub, "not a participant_* folder (earlier scenarios, not read)")
    for path in natural_sort(directory.rglob("*.json")):
        inside = path.relative_to(directory).parts[:-1]
        if "raw" in inside or (_is_config(path) and not inside):
            continue
        if "labeled" in inside:
            continue  # one line for the folder, below
        if name != "ipd_pouring" or (inside and _PARTICIPANT.match(inside[0])):
            scan.ignore(path, "not in a raw/ folder (a serialisation or loose copy, not read)")
    for labeled in natural_sort(p for p in directory.rglob("labeled") if p.is_dir()):
        top = labeled.relative_to(directory).parts[0]
        if name == "ipd_pouring" and not _PARTICIPANT.match(top):
            continue
        scan.ignore(labeled, "keyframe-labelled copies of the raw/ demonstrations, not read")
    return Task(name, SAWYER, CAIRO_LFD_CLONE, directory, scan.configs(directory), tuple(groups))


def _scan_ours(scan: _Scan, root: Path) -> None:
    lfd = root / "cairo_lfd"
    for directory in _subdirs(lfd) if lfd.is_dir() else []:
        scan.add(_our_task(scan, directory.name, directory, SAWYER))
    sim = root / "cairo_2d_sim"
    if sim.is_dir() and any(_PARTICIPANT.match(p.name) for p in _subdirs(sim)):
        scan.add(_2d_task(scan, sim, OURS))


def _2d_task(scan: _Scan, directory: Path, layout: str) -> Task:
    """``participant_*/{input,gold}`` of cairo_2d_sim; other folders are planner output."""
    groups: list[DemoGroup] = []
    for participant in (p for p in _subdirs(directory) if _PARTICIPANT.match(p.name)):
        for sub in _subdirs(participant):
            if sub.name not in ("input", "gold"):
                scan.ignore(sub, "not input/ or gold/ (the lab's planner output, not read)")
                continue
            files = scan.demo_files(sub, AGENT2D)
            groups.extend(_group("cairo_2d_sim", directory, sub, files))
    for other in (p for p in _subdirs(directory) if not _PARTICIPANT.match(p.name)):
        scan.ignore(other, "not a participant_* folder (the lab's planner output, not read)")
    return Task("cairo_2d_sim", AGENT2D, layout, directory, (), tuple(groups))


def _scan_clone(scan: _Scan, root: Path) -> bool:
    """Read ``root`` as a clone of either repository (or its experiment folder); found one?"""
    found = False
    experiments = root / CLONE_EXPERIMENTS
    if not experiments.is_dir() and any((root / k).is_dir() for k in CLONE_TASKS):
        experiments = root
    if experiments.is_dir() and any((experiments / k).is_dir() for k in CLONE_TASKS):
        found = True
        scan.layouts.append(CAIRO_LFD_CLONE)
        for folder, name in CLONE_TASKS.items():
            if (experiments / folder).is_dir():
                scan.add(_clone_task(scan, name, experiments / folder))
        for sub in _subdirs(experiments):
            if not any(folder.startswith(f"{sub.name}/") for folder in CLONE_TASKS):
                scan.ignore(sub, "not one of the published experiment folders read here")
    sim = root / CLONE_2D_EXPERIMENTS
    if sim.is_dir() and any(_PARTICIPANT.match(p.name) for p in _subdirs(sim)):
        found = True
        scan.layouts.append(CAIRO_2D_CLONE)
        scan.add(_2d_task(scan, sim, CAIRO_2D_CLONE))
    return found


def scan_data(root: str | Path, *, check: bool = True) -> DataLayout:
    """Every task under ``root``: our layout, a clone of cairo-lfd or cairo_2d_sim, or a folder
    holding such clones (one level down). ``check`` opens each candidate file to ignore the ones
    that are not demonstrations (``False``: trust the names, for speed)."""
    root = Path(root)
    if not root.is_dir():
        raise DemonstrationError(root, "", "a data directory (it does not exist)")
    scan = _Scan(check)
    before = len(scan.tasks)
    _scan_ours(scan, root)
    if len(scan.tasks) > before:
        scan.layouts.append(OURS)
    if not _scan_clone(scan, root):
        for child in _subdirs(root):
            if child.name not in ("cairo_lfd", "cairo_2d_sim") or (child / "data").is_dir():
                _scan_clone(scan, child)
    return DataLayout(root, tuple(scan.layouts), tuple(scan.tasks), tuple(scan.ignored))


def find_task(directory: str | Path, name: str, *, check: bool = True) -> Task:
    """Task ``name`` in a data directory (see :func:`scan_data`).

    A directory with no task in it is read as that task's own folder of our layout (``poor/``,
    ``good/`` … and its config; for ``cairo_2d_sim`` its ``participant_*/``): the result may then
    have no demonstrations or config, which the caller reports in its own terms. A data
    directory with other tasks but not this one is an error listing them.
    """
    directory = Path(directory)
    layout = scan_data(directory, check=check)
    if layout.tasks:
        return layout.task(name)
    scan = _Scan(check)
    wanted = ALIASES.get(name, name)
    if wanted == "cairo_2d_sim":
        return _2d_task(scan, directory, OURS)
    return _our_task(scan, wanted, directory, SAWYER)
