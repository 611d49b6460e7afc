"""Write episodes as a LeRobot v3.0 dataset, with pyarrow only (not the torch-pulling ``lerobot``).

The layout is LeRobotDataset v3.0's as published (Hugging Face blog "LeRobotDataset:v3.0", the
``huggingface/lerobot`` docs and the ``meta/info.json`` of v3.0 datasets on the Hub, looked up
with the project's ``search``): ``codebase_version "v3.0"``, many episodes per file::

    meta/info.json                              fps, totals, path templates, features
    meta/stats.json                             per feature: min, max, mean, std, count
    meta/tasks.parquet                          task text (the pandas index) → task_index
    meta/episodes/chunk-000/file-000.parquet    one row per episode (below)
    data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet   the frames

A data file holds whole episodes and is closed once it reaches ``data_files_size_in_mb``; a
chunk holds ``chunks_size`` files. There are no videos (``video_path`` null). Episode rows:
``episode_index``, ``tasks`` (list of task texts), ``length``, ``data/chunk_index``,
``data/file_index``, ``dataset_from_index``, ``dataset_to_index`` (global frame ``index`` range,
end exclusive), ``meta/episodes/chunk_index``, ``meta/episodes/file_index``, per feature
``stats/<feature>/<min|max|mean|std|count>``, and ours under ``arc_editor/…`` (name, origin,
source, in_training, native frames and duration; values that are not text JSON-encoded).

Frames (one parquet row each; vectors as fixed-size lists):

- ``observation.state`` float32 (8,): joints ``right_j0 … right_j6`` (rad) + gripper (m);
- ``action`` float32 (8,): the *next* frame's state — the joints and gripper commanded next
  (the last frame repeats its own state: hold);
- ``observation.ee_pose`` float32 (7,): tool position x, y, z (m, base frame) + orientation
  quaternion in **x, y, z, w** order (scalar last, as robosuite and scipy; the project's own
  order is w, x, y, z);
- ``observation.constraints`` float32 (K,): multi-hot of the applied constraints, one column per
  constraint id (sorted); its ``names`` are ``"<id>: <name>"`` (just the id when unnamed), and
  its ``info`` has the ids and names as two lists. The columns are the ids applied anywhere and
  those the constraint set naming them defines; with none at all the feature is left out;
- ``timestamp`` float32 = ``frame_index / fps``, ``frame_index``, ``episode_index``, ``index``
  (global), ``task_index`` int64.

LeRobot assumes a fixed ``fps``; recordings are resampled to it (:mod:`.resample`: joints and
gripper linear, orientation slerp, constraints nearest) and ``info.json`` says so under
``resampling``. Statistics are computed in float64 over the stored float32 values, ``std`` the
population standard deviation (``ddof = 0``), as LeRobot's ``compute_stats`` does; quantiles
(newer LeRobot versions add them) are not written.

The dataset is written into a temporary directory beside the target and renamed into place, so
the target is either absent, the previous dataset (``overwrite``) or complete.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path
from types import ModuleType
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from arc_editor import __version__
from arc_editor.export.episodes import Episode, ExportError, constraint_ids
from arc_editor.export.resample import check_fps, multi_hot, resample
from arc_editor.geometry import wxyz_to_xyzw
from arc_editor.robot import JOINT_NAMES

CODEBASE_VERSION = "v3.0"
CHUNKS_SIZE = 1000
DATA_FILES_SIZE_IN_MB = 100
VIDEO_FILES_SIZE_IN_MB = 200
DATA_PATH = "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
EPISODES_PATH = "meta/episodes/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
DEFAULT_FPS = 20.0
INSTALL_HINT = "pip install 'arc-editor[export]'"

STATE_NAMES = [*JOINT_NAMES, "gripper"]
EE_POSE_NAMES = ["x", "y", "z", "qx", "qy", "qz", "qw"]
CONSTRAINTS = "observation.constraints"
SCALAR_FEATURES = {
    "timestamp": "float32",
    "frame_index": "int64",
    "episode_index": "int64",
    "index": "int64",
    "task_index": "int64",
}
STATS = ("min", "max", "mean", "std", "count")


def require_pyarrow() -> tuple[ModuleType, ModuleType]:
    """``pyarrow`` and ``pyarrow.parquet``, or an :class:`ExportError` naming the extra."""
    try:
        import pyarrow
        import pyarrow.parquet
    except ImportError as exc:
        raise ExportError(f"the LeRobot export needs pyarrow: {INSTALL_HINT}") from exc
    return pyarrow, pyarrow.parquet


def default_task(episode: Episode) -> str:
    """An episode's task text: its metadata ``task``, else its scene's, else a generic one."""
    metadata = episode.demo.metadata
    if isinstance(metadata.get("task"), str) and metadata["task"].strip():
        return str(metadata["task"]).strip()
    scene = metadata.get("scene")
    return f"{scene} (Sawyer demonstration)" if scene else "Sawyer demonstration"


def episode_columns(
    episode: Episode, ids: list[str], fps: float, episode_index: int, task_index: int, start: int
) -> dict[str, NDArray[Any]]:
    """The frames of one episode, resampled to ``fps``, column by column in their stored dtypes."""
    frames = resample(episode.demo, fps)
    state = np.hstack([frames.q, frames.gripper[:, None]]).astype(np.float32)
    action = np.vstack([state[1:], state[-1:]])
    ee_pose = np.hstack([frames.positions, wxyz_to_xyzw(frames.quaternions_wxyz)])
    count = frames.n_frames
    constraints = {CONSTRAINTS: multi_hot(frames.applied, ids).astype(np.float32)} if ids else {}
    return {
        "observation.state": state,
        "action": action,
        "observation.ee_pose": ee_pose.astype(np.float32),
        **constraints,
        "timestamp": frames.timestamps.astype(np.float32),
        "frame_index": np.arange(count, dtype=np.int64),
        "episode_index": np.full(count, episode_index, dtype=np.int64),
        "index": np.arange(start, start + count, dtype=np.int64),
        "task_index": np.full(count, task_index, dtype=np.int64),
    }


def feature_stats(values: NDArray[Any]) -> dict[str, list[float] | list[int]]:
    """min, max, mean, std (ddof 0) per dimension in float64, and the frame count."""
    as_2d = np.asarray(values, dtype=np.float64).reshape(len(values), -1)
    return {
        "min": as_2d.min(axis=0).tolist(),
        "max": as_2d.max(axis=0).tolist(),
        "mean": as_2d.mean(axis=0).tolist(),
        "std": as_2d.std(axis=0).tolist(),
        "count": [len(values)],
    }


def features(ids: list[str], names: dict[str, str]) -> dict[str, dict[str, Any]]:
    """``info.json``'s ``features``: dtype, shape and names of every column."""
    labels = [f"{cid}: {names[cid]}" if names.get(cid) else cid for cid in ids]
    table: dict[str, dict[str, Any]] = {
        "observation.state": {"dtype": "float32", "shape": [8], "names": STATE_NAMES},
        "action": {"dtype": "float32", "shape": [8], "names": STATE_NAMES},
        "observation.ee_pose": {"dtype": "float32", "shape": [7], "names": EE_POSE_NAMES},
        CONSTRAINTS: {
            "dtype": "float32",
            "shape": [len(ids)],
            "names": labels,
            "info": {
                "encoding": "multi-hot: 1.0 where the constraint is applied at the frame",
                "constraint_ids": ids,
                "constraint_names": [names.get(cid, "") for cid in ids],
            },
        },
    }
    if not ids:  # no constraint anywhere: a zero-width list column is not valid Arrow
        del table[CONSTRAINTS]
    for name, dtype in SCALAR_FEATURES.items():
        table[name] = {"dtype": dtype, "shape": [1], "names": None}
    return table


def _arrow_column(pa: ModuleType, values: NDArray[Any]) -> Any:
    if values.ndim == 1:
        return pa.array(values)
    width = values.shape[1]
    flat = pa.array(values.reshape(-1))
    return pa.FixedSizeListArray.from_arrays(flat, width)


def _table(pa: ModuleType, columns: dict[str, NDArray[Any]]) -> Any:
    return pa.table({name: _arrow_column(pa, values) for name, values in columns.items()})


def _tasks_table(pa: ModuleType, tasks: list[str]) -> Any:
    """Task texts as the pandas index (LeRobot reads ``tasks.index``) and ``task_index``."""
    pandas_meta = {
        "index_columns": ["task"],
        "column_indexes": [],
        "columns": [
            {
                "name": "task_index",
                "field_name": "task_index",
                "pandas_type": "int64",
                "numpy_type": "int64",
                "metadata": None,
            },
            {
                "name": "task",
                "field_name": "task",
                "pandas_type": "unicode",
                "numpy_type": "object",
                "metadata": None,
            },
        ],
        "creator": {"library": "arc-editor", "version": __version__},
        "pandas_version": "2.2.3",
    }
    table = pa.table(
        {"task_index": pa.array(range(len(tasks)), pa.int64()), "task": pa.array(tasks)}
    )
    return table.replace_schema_metadata({b"pandas": json.dumps(pandas_meta).encode()})


class LeRobotExport(NamedTuple):
    """What was written."""

    root: Path
    episodes: int
    frames: int
    data_files: list[str]
    info: dict[str, Any]


def check_target(target: Path, overwrite: bool) -> None:
    """Refuse a target that is a file, or a non-empty directory unless ``overwrite``."""
    if target.is_file() or (target.is_symlink() and not target.is_dir()):
        raise ExportError(f"{target}: exists and is not a directory (the dataset is a directory)")
    if target.is_dir() and any(target.iterdir()) and not overwrite:
        raise ExportError(f"{target}: exists and is not empty; choose another -o or --overwrite")


def write_lerobot(
    episodes: Sequence[Episode],
    target: str | Path,
    *,
    fps: float = DEFAULT_FPS,
    names: dict[str, str] | None = None,
    task: str | None = None,
    overwrite: bool = False,
    data_files_size_in_mb: float = DATA_FILES_SIZE_IN_MB,
    progress: Callable[[str, int, int], None] | None = None,
) -> LeRobotExport:
    """Write ``episodes`` as a LeRobot v3.0 dataset at ``target`` (see the module docstring)."""
    pa, pq = require_pyarrow()
    fps = check_fps(fps)
    root = Path(target)
    if not episodes:
        raise ExportError("no episodes to export")
    check_target(root, overwrite)
    ids = constraint_ids(episodes, names or {})
    names = {cid: (names or {}).get(cid, "") for cid in ids}
    task_texts = [task or default_task(episode) for episode in episodes]
    tasks = list(dict.fromkeys(task_texts))
    root.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{root.name}.", suffix=".tmp", dir=root.parent))
    try:
        info = _write(
            pa, pq, staging, episodes, ids, names, task_texts, tasks, fps,
            data_files_size_in_mb, progress,
        )  # fmt: skip
        _install(staging, root)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    data_files = sorted(str(p.relative_to(root)) for p in (root / "data").rglob("*.parquet"))
    return LeRobotExport(root, len(episodes), info["total_frames"], data_files, info)


def _install(staging: Path, root: Path) -> None:
    """Rename the finished dataset into place (an old one is moved aside, then removed)."""
    old: Path | None = None
    if root.is_dir():
        if any(root.iterdir()):
            old = Path(tempfile.mkdtemp(prefix=f".{root.name}.", suffix=".old", dir=root.parent))
            os.replace(root, old / root.name)
        else:
            root.rmdir()
    os.replace(staging, root)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def _write(
    pa: ModuleType,
    pq: ModuleType,
    root: Path,
    episodes: Sequence[Episode],
    ids: list[str],
    names: dict[str, str],
    task_texts: list[str],
    tasks: list[str],
    fps: float,
    data_files_size_in_mb: float,
    progress: Callable[[str, int, int], None] | None,
) -> dict[str, Any]:
    limit = data_files_size_in_mb * 1024 * 1024
    chunk, file, pending_bytes, start = 0, 0, 0, 0
    pending: list[dict[str, NDArray[Any]]] = []
    rows: list[dict[str, Any]] = []
    everything: dict[str, list[NDArray[Any]]] = {}

    def flush() -> None:
        nonlocal chunk, file, pending_bytes
        if not pending:
            return
        merged = {key: np.concatenate([c[key] for c in pending]) for key in pending[0]}
        path = root / DATA_PATH.format(chunk_index=chunk, file_index=file)
        path.parent.mkdir(parents=True, exist_ok=True)
        pq.write_table(_table(pa, merged), path)
        pending.clear()
        pending_bytes = 0
        file += 1
        if file >= CHUNKS_SIZE:
            chunk, file = chunk + 1, 0

    for index, episode in enumerate(episodes):
        columns = episode_columns(episode, ids, fps, index, tasks.index(task_texts[index]), start)
        length = len(columns["index"])
        size = sum(values.nbytes for values in columns.values())
        if pending and pending_bytes + size > limit:
            flush()
        pending.append(columns)
        pending_bytes += size
        row: dict[str, Any] = {
            "episode_index": index,
            "tasks": [task_texts[index]],
            "length": length,
            "data/chunk_index": chunk,
            "data/file_index": file,
            "dataset_from_index": start,
            "dataset_to_index": start + length,
            "meta/episodes/chunk_index": 0,
            "meta/episodes/file_index": 0,
        }
        for feature, values in columns.items():
            for stat, value in feature_stats(values).items():
                row[f"stats/{feature}/{stat}"] = value
            everything.setdefault(feature, []).append(values)
        for key, value in episode.metadata().items():
            row[f"arc_editor/{key}"] = json.dumps(value) if not isinstance(value, str) else value
        rows.append(row)
        start += length
        if progress is not None:
            progress("exporting", index + 1, len(episodes))
    flush()

    meta = root / "meta"
    episodes_path = root / EPISODES_PATH.format(chunk_index=0, file_index=0)
    episodes_path.parent.mkdir(parents=True, exist_ok=True)
    pq.write_table(pa.Table.from_pylist(rows), episodes_path)
    pq.write_table(_tasks_table(pa, tasks), meta / "tasks.parquet")
    stats = {feature: feature_stats(np.concatenate(parts)) for feature, parts in everything.items()}
    _write_json(meta / "stats.json", stats)
    info = {
        "codebase_version": CODEBASE_VERSION,
        "robot_type": "sawyer",
        "total_episodes": len(episodes),
        "total_frames": start,
        "total_tasks": len(tasks),
        "chunks_size": CHUNKS_SIZE,
        "data_files_size_in_mb": data_files_size_in_mb,
        "video_files_size_in_mb": VIDEO_FILES_SIZE_IN_MB,
        "fps": int(fps) if float(fps).is_integer() else fps,
        "splits": {"train": f"0:{len(episodes)}"},
        "data_path": DATA_PATH,
        "video_path": None,
        "features": features(ids, names),
        "resampling": {
            "fps": fps,
            "why": "LeRobot expects a fixed fps; the recordings are irregular, so every "
            "episode was resampled at timestamp = frame_index / fps from its first frame",
            "joints_and_gripper": "linear interpolation",
            "ee_position": "linear interpolation",
            "ee_orientation": "slerp (quaternion x, y, z, w; w >= 0)",
            "constraints": "nearest recorded frame (ties: the earlier)",
            "action": "the next frame's observation.state (the last frame holds)",
        },
        "exporter": {
            "name": "arc-editor export lerobot",
            "arc_editor_version": __version__,
            "format": f"LeRobotDataset {CODEBASE_VERSION}",
        },
    }
    _write_json(meta / "info.json", info)
    return info


def _write_json(path: Path, payload: Any) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(payload, indent=4, allow_nan=False) + "\n", encoding="utf-8")


def read_frames(root: str | Path) -> dict[str, NDArray[Any]]:
    """Every data file's columns concatenated in ``index`` order, as numpy arrays (for tests and
    checks: vectors (N, width), scalars (N,), in the stored dtype)."""
    _, pq = require_pyarrow()
    base = Path(root)
    files = sorted((base / "data").rglob("*.parquet"))
    parts = [pq.read_table(path) for path in files]
    columns: dict[str, NDArray[Any]] = {}
    for name in parts[0].column_names if parts else []:
        arrays = []
        for table in parts:
            column = table.column(name).combine_chunks()
            if hasattr(column, "flatten") and hasattr(column.type, "list_size"):
                width = column.type.list_size
                arrays.append(column.flatten().to_numpy().reshape(-1, width))
            else:
                arrays.append(column.to_numpy())
        columns[name] = np.concatenate(arrays)
    return columns
