"""Write episodes as a robomimic HDF5 dataset, with h5py only (not ``robomimic`` / robosuite envs).

The structure is robomimic's published one ("Dataset Structure" in the robomimic docs,
robomimic.github.io/docs/datasets/overview.html, v0.2–v0.5, looked up with ``search``)::

    data                      group; attrs total (samples over all demos) and env_args (JSON)
    data/demo_<i>             group per episode, i = 0, 1, …; attr num_samples
        actions               (N, 8) float64: the next frame's joints + gripper (last: hold)
        rewards               (N,) float64: 0, and 1 at the last frame (a finished demonstration)
        dones                 (N,) int64: 0, and 1 at the last frame
        obs/joint_pos         (N, 7) float64 rad, joints right_j0 … right_j6
        obs/eef_pos           (N, 3) float64 m, tool position in the base frame
        obs/eef_quat          (N, 4) float64, tool orientation in robosuite's order x, y, z, w
        obs/gripper           (N, 1) float64 m, gripper opening
        obs/constraints       (N, K) uint8 multi-hot; attrs names ("<id>: <name>"),
                              constraint_ids, constraint_names
        obs/time              (N,) float64 s, the recording's own time stamps
        next_obs/…            the same keys one frame later (the last frame repeats itself)
    mask/train                the demo names (bytes), robomimic's filter key for training

robomimic stores the frames as recorded, so nothing is resampled: ``obs/time`` keeps the native
(irregular) clock. ``env_args`` names no simulator environment (this is real or editor data):
``env_name`` is ``arc-editor/<scene>``, ``env_type`` robomimic's robosuite type 1 because the
robot model is robosuite's Sawyer (the docs name the key ``env_type``; robomimic's
``env_utils.get_env_type`` reads ``type``, so both are written), and ``env_kwargs`` says what
the actions are. ``next_obs`` is written because robomimic's datasets load it by default
(``hdf5_load_next_obs``).
Every demo group also carries our provenance attrs (``arc_editor_*``). The file is written to a
temporary file beside the target and renamed into place.
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path
from types import ModuleType
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from arc_editor import __version__
from arc_editor.export.episodes import Episode, ExportError, constraint_ids
from arc_editor.export.resample import multi_hot
from arc_editor.geometry import wxyz_to_xyzw
from arc_editor.robot import JOINT_NAMES

FORMAT = "robomimic HDF5 (dataset structure of robomimic v0.2-v0.5)"
ROBOSUITE_ENV_TYPE = 1
INSTALL_HINT = "pip install 'arc-editor[export]'"


def require_h5py() -> ModuleType:
    """``h5py``, or an :class:`ExportError` naming the extra that installs it."""
    try:
        import h5py
    except ImportError as exc:
        raise ExportError(f"the robomimic export needs h5py: {INSTALL_HINT}") from exc
    return h5py


class RobomimicExport(NamedTuple):
    """What was written."""

    path: Path
    demos: int
    samples: int


def demo_arrays(episode: Episode, ids: list[str]) -> dict[str, NDArray[Any]]:
    """One episode's datasets (paths relative to its ``demo_<i>`` group), native frames."""
    demo = episode.demo
    joints = np.asarray(demo.q, dtype=np.float64)
    gripper = np.asarray(demo.gripper, dtype=np.float64)[:, None]
    state = np.hstack([joints, gripper])
    n = demo.n_frames
    last = np.zeros(n)
    last[-1] = 1.0
    obs = {
        "joint_pos": joints,
        "eef_pos": np.asarray(demo.positions, dtype=np.float64),
        "eef_quat": wxyz_to_xyzw(demo.quaternions_wxyz),
        "gripper": gripper,
        "constraints": multi_hot(demo.applied, ids),
        "time": np.asarray(demo.times, dtype=np.float64),
    }
    return {
        "actions": np.vstack([state[1:], state[-1:]]),
        "rewards": last,
        "dones": last.astype(np.int64),
        **{f"obs/{key}": values for key, values in obs.items()},
        **{f"next_obs/{key}": np.concatenate([v[1:], v[-1:]]) for key, v in obs.items()},
    }


def env_args(episodes: Sequence[Episode]) -> dict[str, Any]:
    """``data.attrs["env_args"]``: what robomimic reads to know the environment (see module)."""
    scenes = sorted({str(e.demo.metadata.get("scene") or "none") for e in episodes})
    return {
        "env_name": f"arc-editor/{'+'.join(scenes)}",
        "env_type": ROBOSUITE_ENV_TYPE,
        "type": ROBOSUITE_ENV_TYPE,
        "env_kwargs": {
            "robots": ["Sawyer"],
            "controller": "JOINT_POSITION (absolute): actions are the next joints + gripper",
            "action_names": [*JOINT_NAMES, "gripper"],
            "eef_quat_order": "xyzw",
            "simulated": False,
            "exporter": f"arc-editor {__version__}",
        },
    }


def write_robomimic(
    episodes: Sequence[Episode],
    target: str | Path,
    *,
    names: dict[str, str] | None = None,
    overwrite: bool = False,
    progress: Callable[[str, int, int], None] | None = None,
) -> RobomimicExport:
    """Write ``episodes`` to the HDF5 file ``target`` (see the module docstring)."""
    h5py = require_h5py()
    path = Path(target)
    if not episodes:
        raise ExportError("no episodes to export")
    if path.is_dir():
        raise ExportError(f"{path}: is a directory (give the .hdf5 file to write)")
    if path.exists() and not overwrite:
        raise ExportError(f"{path}: exists; choose another -o or --overwrite")
    ids = constraint_ids(episodes, names or {})
    names = {cid: (names or {}).get(cid, "") for cid in ids}
    labels = [f"{cid}: {names[cid]}" if names[cid] else cid for cid in ids]
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp_name, 0o666 & ~umask)  # mkstemp makes 0600; give what a plain open() would
    total = 0
    try:
        with h5py.File(tmp_name, "w") as handle:
            handle.attrs["arc_editor_version"] = __version__
            handle.attrs["arc_editor_format"] = FORMAT
            data = handle.create_group("data")
            demo_names: list[str] = []
            for index, episode in enumerate(episodes):
                name = f"demo_{index}"
                group = data.create_group(name)
                arrays = demo_arrays(episode, ids)
                for key, values in arrays.items():
                    group.create_dataset(key, data=values)
                for where in ("obs", "next_obs"):
                    constraints = group[f"{where}/constraints"]
                    constraints.attrs["names"] = labels
                    constraints.attrs["constraint_ids"] = ids
                    constraints.attrs["constraint_names"] = [names[cid] for cid in ids]
                group.attrs["num_samples"] = episode.demo.n_frames
                for key, value in episode.metadata().items():
                    if value is not None:  # HDF5 attributes have no null
                        group.attrs[f"arc_editor_{key}"] = value
                total += episode.demo.n_frames
                demo_names.append(name)
                if progress is not None:
                    progress("exporting", index + 1, len(episodes))
            data.attrs["total"] = total
            data.attrs["env_args"] = json.dumps(env_args(episodes))
            mask = handle.create_group("mask")
            mask.create_dataset("train", data=np.array(demo_names, dtype="S"))
            handle.flush()
        with open(tmp_name, "rb+") as raw:
            os.fsync(raw.fileno())
        os.replace(tmp_name, path)
    except BaseException:
        Path(tmp_name).unlink(missing_ok=True)
        raise
    return RobomimicExport(path, len(episodes), total)
