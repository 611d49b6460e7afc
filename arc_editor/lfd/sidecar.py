"""The content-addressed arrays file beside a JSON file: ``<name>.<sha16>.npz``.

Skill and session files keep their arrays in an NPZ beside the JSON and name it (and its SHA-256)
in the JSON. The name carries the hash, so writing new arrays never touches the ones the JSON on
disk still names: a crash between the two renames leaves the old pair intact and loadable, and a
JSON paired with the wrong or a torn NPZ is rejected instead of silently mis-loaded.

Write order, each step atomic: :func:`write_sidecar`, then the JSON, then
:func:`remove_unreferenced_arrays`.
"""

from __future__ import annotations

import glob
import hashlib
import re
from pathlib import Path

from arc_editor.errors import InputFileError
from arc_editor.fileio import atomic_write_bytes, read_bytes

ARRAYS_NAME = re.compile(r"\.[0-9a-f]{16}\.npz$")
"""How a content-addressed arrays file name ends: ``.<first 16 hex digits of SHA-256>.npz``."""


def arrays_name(path: str | Path, sha256: str) -> str:
    """The arrays file of the JSON file ``path`` holding arrays with this SHA-256."""
    return Path(path).name.removesuffix(".json") + f".{sha256[:16]}.npz"


def write_sidecar(path: str | Path, data: bytes) -> tuple[str, str]:
    """Write ``data`` as the arrays file of the JSON file ``path`` (atomically; an identical file
    already there is kept); returns ``(file name, sha256)`` for the JSON to name."""
    sha = hashlib.sha256(data).hexdigest()
    target = Path(path).with_name(arrays_name(path, sha))
    if not (target.is_file() and hashlib.sha256(target.read_bytes()).hexdigest() == sha):
        atomic_write_bytes(target, data)
    return target.name, sha


def read_sidecar(
    path: str | Path, file: str, sha256: str, *, error: type[InputFileError]
) -> tuple[Path, bytes]:
    """The arrays file ``file`` beside the JSON file ``path``, read (bounded) and checked against
    the SHA-256 the JSON names; ``error`` names the arrays file and what is wrong."""
    npz_path = Path(path).with_name(file)
    try:
        data = read_bytes(npz_path, error=error)
    except error as exc:
        raise error(npz_path, "", f"arrays file missing or unreadable: {exc.expected}") from exc
    if hashlib.sha256(data).hexdigest() != sha256:
        raise error(npz_path, "", "does not match its JSON file (SHA-256 differs)")
    return npz_path, data


def remove_unreferenced_arrays(path: str | Path, keep: set[str]) -> list[Path]:
    """After the JSON ``path`` was renamed into place: delete its older arrays files (and a
    legacy ``<name>.npz``) whose names are not in ``keep``."""
    target = Path(path)
    stem = target.name.removesuffix(".json")
    removed = []
    for candidate in target.parent.glob(f"{glob.escape(stem)}.*npz"):
        name = candidate.name
        legacy = name == f"{stem}.npz"
        addressed = name.startswith(f"{stem}.") and bool(ARRAYS_NAME.fullmatch(name[len(stem) :]))
        if (legacy or addressed) and name not in keep:
            candidate.unlink(missing_ok=True)
            removed.append(candidate)
    return removed
