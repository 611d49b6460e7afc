"""Reading and writing demonstrations: our own columnar JSON format and auto-detected imports.

Our format (``.json`` or ``.json.gz``)::

    {"schema": "arc-editor/demonstration", "version": 1, "metadata": {...},
     "frames": {"time": [N], "q": [[7] * N], "position": [[3] * N],
                "quaternion_wxyz": [[4] * N], "gripper": [N],
                "applied_constraints": [[ids] * N], "triggered_constraints": [[ids] * N]}}

It is columnar so a thousand-frame file converts with one numpy call per column. Floats are
written with ``repr`` (what :mod:`json` does), so save → load is exact. ``position`` and
``quaternion_wxyz`` may be left out of hand-written files: they are then recomputed by FK.
The ``metadata["file"]`` key is the file a demonstration was loaded from: it is set on load and
never saved (``metadata["source"]`` keeps the provenance instead).
"""

from __future__ import annotations

import functools
import re
from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

import numpy as np
from numpy.typing import NDArray

from arc_editor.demos._checks import (
    check_times,
    check_unit_quaternions,
    constraint_ids,
    demo_name,
    describe,
    number_column,
    vector_column,
)
from arc_editor.demos.cairo import demonstration_from_cairo, is_cairo_2d, is_cairo_lfd
from arc_editor.demos.model import Demonstration
from arc_editor.errors import DemonstrationError
from arc_editor.fileio import atomic_write_json, read_json
from arc_editor.validation import (
    expect_column,
    expect_dict,
    expect_key,
    expect_str,
)

if TYPE_CHECKING:
    from arc_editor.robot import Sawyer

SCHEMA = "arc-editor/demonstration"
VERSION = 1
ARC_FORMAT = "arc-editor"
DEMO_SUFFIXES: tuple[str, ...] = (".json", ".json.gz")
NOT_DEMO_STEMS: frozenset[str] = frozenset({"config"})
"""cairo-lfd keeps ``config.json`` (the constraint set) beside its demonstrations."""

PathT = TypeVar("PathT", str, Path)


@functools.cache
def default_robot() -> Sawyer:
    """One shared Sawyer for FK when the caller passes none (it is thread-safe)."""
    from arc_editor.robot import Sawyer

    return Sawyer()


def fk_pose(
    demo: Demonstration, robot: Sawyer | None = None
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """FK of the demonstration's joints: positions (N, 3) and quaternions wxyz (N, 4), w ≥ 0.

    Kept apart from ``demo.positions`` (the recorded pose) so the two can be compared.
    """
    robot = robot or default_robot()
    return robot.fk_pose(demo.q)


# --------------------------------------------------------------------------- saving


def _jsonable(value: Any, where: str) -> Any:
    """Metadata as plain JSON types (paths become strings, numpy scalars Python numbers)."""
    if value is None or isinstance(value, bool | int | float | str):
        return value
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, dict):
        return {str(key): _jsonable(item, f"{where}.{key}") for key, item in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(item, f"{where}[{index}]") for index, item in enumerate(value)]
    if isinstance(value, set | frozenset):
        return sorted(_jsonable(item, where) for item in value)
    raise TypeError(f"{where} of type {type(value).__name__} cannot be saved as JSON")


def _id_lists(sets: list[frozenset[str]]) -> list[list[str]]:
    cache: dict[frozenset[str], list[str]] = {}
    return [cache.setdefault(ids, sorted(ids)) for ids in sets]


def demonstration_to_json(demo: Demonstration) -> dict[str, Any]:
    """Our file format as a JSON-ready dict (see the module docstring)."""
    metadata = {key: value for key, value in demo.metadata.items() if key != "file"}
    return {
        "schema": SCHEMA,
        "version": VERSION,
        "metadata": _jsonable(metadata, "metadata"),
        "frames": {
            "time": demo.times.tolist(),
            "q": demo.q.tolist(),
            "position": demo.positions.tolist(),
            "quaternion_wxyz": demo.quaternions_wxyz.tolist(),
            "gripper": demo.gripper.tolist(),
            "applied_constraints": _id_lists(demo.applied),
            "triggered_constraints": _id_lists(demo.triggered),
        },
    }


def save_demonstration(demo: Demonstration, path: str | Path) -> Path:
    """Write ``demo`` in our format, atomically; gzipped when the name ends in ``.gz``."""
    return atomic_write_json(path, demonstration_to_json(demo), indent=None)


# --------------------------------------------------------------------------- loading


FRAME_COLUMNS: tuple[str, ...] = (
    "time",
    "q",
    "position",
    "quaternion_wxyz",
    "gripper",
    "applied_constraints",
    "triggered_constraints",
)
"""The columns of ``frames``; any other key is refused (a misspelt ``quaternion_wxzy`` would
otherwise be silently replaced by FK)."""

TOP_KEYS: tuple[str, ...] = ("schema", "version", "metadata", "frames")

METADATA_STRINGS: tuple[str, ...] = ("name", "source", "format", "robot", "pose_source")
"""Metadata keys the editor reads as text (``scene`` may also be ``null``)."""


def _check_metadata(metadata: dict[str, Any], path: Path) -> None:
    for key in METADATA_STRINGS:
        if key in metadata:
            expect_str(metadata[key], path, f"metadata.{key}", DemonstrationError)
    if metadata.get("scene") is not None:
        expect_str(metadata["scene"], path, "metadata.scene", DemonstrationError)


def demonstration_from_json(
    payload: Any, path: str | Path, robot: Sawyer | None = None
) -> Demonstration:
    """Build a :class:`Demonstration` from our parsed format; FK fills a missing pose."""
    path = Path(path)
    if not isinstance(payload, dict) or payload.get("schema") != SCHEMA:
        raise DemonstrationError(path, "schema", f"{SCHEMA!r}")
    version = payload.get("version")
    if type(version) is not int or version != VERSION:
        raise DemonstrationError(
            path, "version", f"{VERSION} (this ARC Editor reads version {VERSION}; got {version!r})"
        )
    for key in payload:
        if key not in TOP_KEYS:
            raise DemonstrationError(path, key, f"one of the keys {', '.join(TOP_KEYS)}")
    metadata = expect_dict(payload.get("metadata", {}), path, "metadata", DemonstrationError)
    _check_metadata(metadata, path)
    frames = expect_dict(
        expect_key(payload, "frames", path, "", DemonstrationError),
        path,
        "frames",
        DemonstrationError,
        what="an object of columns",
    )
    for key in frames:
        if key not in FRAME_COLUMNS:
            raise DemonstrationError(
                path, f"frames.{key}", f"one of the columns {', '.join(FRAME_COLUMNS)}"
            )

    raw_times = expect_column(frames, "time", None, path, DemonstrationError)
    n = len(raw_times)
    if n == 0:
        raise DemonstrationError(path, "frames.time", "at least one frame (the demo is empty)")
    times = number_column(raw_times, path, lambda i: f"frames.time[{i}]")
    check_times(times, path, lambda i: f"frames.time[{i}]")
    q = vector_column(
        expect_column(frames, "q", n, path, DemonstrationError),
        7,
        path,
        lambda i: f"frames.q[{i}]",
        "joint angles",
    )
    gripper = number_column(
        expect_column(frames, "gripper", n, path, DemonstrationError),
        path,
        lambda i: f"frames.gripper[{i}]",
    )
    cache: dict[tuple[Any, ...], frozenset[str]] = {}
    applied = [
        constraint_ids(ids, path, f"frames.applied_constraints[{i}]", cache)
        for i, ids in enumerate(
            expect_column(frames, "applied_constraints", n, path, DemonstrationError)
        )
    ]
    triggered = (
        [
            constraint_ids(ids, path, f"frames.triggered_constraints[{i}]", cache)
            for i, ids in enumerate(
                expect_column(frames, "triggered_constraints", n, path, DemonstrationError)
            )
        ]
        if "triggered_constraints" in frames
        else []
    )
    fk: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None
    if "position" in frames:
        positions = vector_column(
            expect_column(frames, "position", n, path, DemonstrationError),
            3,
            path,
            lambda i: f"frames.position[{i}]",
        )
    else:
        fk = (robot or default_robot()).fk_pose(q)
        positions = fk[0]
    if "quaternion_wxyz" in frames:
        quats = vector_column(
            expect_column(frames, "quaternion_wxyz", n, path, DemonstrationError),
            4,
            path,
            lambda i: f"frames.quaternion_wxyz[{i}]",
        )
        check_unit_quaternions(quats, path, lambda i: f"frames.quaternion_wxyz[{i}]")
    else:
        fk = fk or (robot or default_robot()).fk_pose(q)
        quats = fk[1]

    metadata = dict(metadata)
    metadata.setdefault("name", demo_name(path))
    metadata.setdefault("source", str(path))
    metadata.setdefault("format", ARC_FORMAT)
    metadata.setdefault("robot", "sawyer")
    metadata.setdefault("scene", None)
    if fk is not None:
        metadata["pose_source"] = "fk"
    metadata["file"] = str(path)
    return Demonstration(
        times=times,
        q=q,
        positions=np.ascontiguousarray(positions),
        quaternions_wxyz=np.ascontiguousarray(quats),
        gripper=gripper,
        applied=applied,
        triggered=triggered,
        metadata=metadata,
    )


def detect_format(payload: Any) -> str | None:
    """``"arc-editor"``, ``"cairo-lfd"``, ``"cairo-2d-sim"`` or ``None`` for parsed JSON."""
    if isinstance(payload, dict) and payload.get("schema") == SCHEMA:
        return ARC_FORMAT
    if is_cairo_lfd(payload):
        return "cairo-lfd"
    if is_cairo_2d(payload):
        return "cairo-2d-sim"
    return None


def load_demonstration(path: str | Path, robot: Sawyer | None = None) -> Demonstration:
    """Load a Sawyer demonstration in our format or cairo-lfd's, detected from the content.

    Raises :class:`DemonstrationError` naming the file (and the frame, when one is at fault).
    """
    path = Path(path)
    payload = read_json(path, error=DemonstrationError)
    kind = detect_format(payload)
    if kind == ARC_FORMAT:
        return demonstration_from_json(payload, path, robot)
    if kind == "cairo-lfd":
        return demonstration_from_cairo(payload, path)
    if isinstance(payload, list) and not payload:
        raise DemonstrationError(path, "", "at least one frame (the list of frames is empty)")
    if kind == "cairo-2d-sim":
        raise DemonstrationError(
            path,
            "",
            "a Sawyer demonstration (this is a cairo_2d_sim 2D recording: "
            "read it with load_2d_demonstration)",
        )
    if isinstance(payload, dict) and "schema" in payload:
        raise DemonstrationError(path, "schema", f"{SCHEMA!r} (got {describe(payload['schema'])})")
    raise DemonstrationError(
        path,
        "",
        f"a demonstration: an {SCHEMA!r} object or a cairo-lfd list of frames with "
        f"robot.joints (got {describe(payload)})",
    )


def load_demonstrations(
    paths: Iterable[str | Path], robot: Sawyer | None = None, *, progress: bool = False
) -> tuple[list[Demonstration], list[DemonstrationError]]:
    """Load each file on its own, so one bad file is reported without losing the others.

    ``progress`` shows a tqdm bar on stderr (the CLI turns it on for many files on a tty).
    """
    items: Iterable[str | Path] = list(paths)
    if progress:
        from tqdm import tqdm

        items = tqdm(items, desc="loading", unit="file", leave=False)
    demos: list[Demonstration] = []
    errors: list[DemonstrationError] = []
    for path in items:
        try:
            demos.append(load_demonstration(path, robot))
        except DemonstrationError as exc:
            errors.append(exc)
    return demos, errors


# --------------------------------------------------------------------------- finding files

_DIGITS = re.compile(r"(\d+)")


def natural_key(path: str | Path) -> tuple[tuple[Any, ...], str]:
    """Sort key that compares digit runs as numbers: ``demo9`` < ``demo10``."""
    text = str(path)
    parts = _DIGITS.split(text)
    key = tuple(int(part) if index % 2 else part.casefold() for index, part in enumerate(parts))
    return key, text


def natural_sort(paths: Iterable[PathT]) -> list[PathT]:
    """``paths`` sorted naturally (``raw_demonstration10`` after ``raw_demonstration9``)."""
    return sorted(paths, key=natural_key)


def is_demo_file(path: Path) -> bool:
    """A ``*.json`` / ``*.json.gz`` file that is not a cairo-lfd ``config.json``."""
    return (
        path.is_file()
        and path.name.endswith(DEMO_SUFFIXES)
        and demo_name(path) not in NOT_DEMO_STEMS
    )


def find_demo_files(directory: str | Path, *, recursive: bool = False) -> list[Path]:
    """The demonstration files of ``directory`` (``*.json``, ``*.json.gz``), naturally sorted.

    ``config.json(.gz)`` is skipped: cairo-lfd stores its constraint set beside the demos.
    """
    root = Path(directory)
    candidates = root.rglob("*") if recursive else root.iterdir()
    return natural_sort(path for path in candidates if is_demo_file(path))
