"""Atomic file writes and bounded JSON reads shared by every file format of the project.

A write goes to a temporary file in the same directory, is flushed and fsync'ed, then renamed over
the target and the directory fsync'ed: a crash at any moment leaves either the old file or the new
one, never a torn file. A kill between the temp write and the rename leaves a ``.<name>.XXXXXXXX
.tmp`` orphan, which :func:`remove_stale_temp_files` clears.

A read never trusts the file: its size, its decompressed size and its nesting depth are bounded
before anything is built from it, and every failure is the caller's named error (naming the
file), never a ``RecursionError``, ``MemoryError`` or a bare ``OSError``.
"""

from __future__ import annotations

import gzip
import json
import os
import re
import stat
import tempfile
import time
import zlib
from pathlib import Path
from typing import Any

import numpy as np

from arc_editor.errors import InputFileError
from arc_editor.validation import json_kind

MAX_FILE_BYTES = 256 * 1024 * 1024
"""Default cap on a file read and on its decompressed size (256 MiB), used when a reader passes
no ``max_bytes`` (looked up at each call, so a test may lower it). The largest real file (an IPD
pouring demonstration) is 1.7 MB decompressed, 180 KB gzipped."""

MAX_JSON_DEPTH = 64
"""Default cap on JSON nesting. Our deepest legitimate files (skills, the golden UI state) nest
7 levels; Python's parser recurses per level and overflows the stack near 1,000."""

TEMP_NAME = re.compile(r"\.(?P<target>.+)\.(?P<random>[a-z0-9_]{8})\.tmp")
"""An atomic write's temporary file: ``.<target>.<8 random characters>.tmp`` (what
:func:`tempfile.mkstemp` makes with our prefix and suffix)."""

_GZIP_MAGIC = b"\x1f\x8b"
_JSON_STRING = re.compile(rb'"[^"\\]*(?:\\.[^"\\]*)*"', re.DOTALL)
_NOT_BRACKETS = bytes(b for b in range(256) if b not in b"[]{}")


# --------------------------------------------------------------------------- writing


def _fsync_directory(directory: Path) -> None:
    """Make a rename durable: fsync the directory entry (not supported everywhere, e.g. Windows)."""
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def atomic_write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (temp file in the same directory + rename)."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    try:
        # mkstemp creates 0600; give the file the mode a plain open() would (or keep the old one).
        try:
            mode = target.stat().st_mode & 0o777
        except FileNotFoundError:
            umask = os.umask(0)
            os.umask(umask)
            mode = 0o666 & ~umask
        os.chmod(tmp_name, mode)
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp_name, target)
    except BaseException:
        Path(tmp_name).unlink(missing_ok=True)
        raise
    _fsync_directory(target.parent)
    return target


def atomic_write_json(path: str | Path, payload: Any, *, indent: int | None = 1) -> Path:
    """Serialise ``payload`` as JSON (gzip if the name ends in ``.gz``) and write it atomically."""
    text = json.dumps(payload, indent=indent, allow_nan=False)
    data = text.encode("utf-8") + b"\n"
    if str(path).endswith(".gz"):
        data = gzip.compress(data, mtime=0)
    return atomic_write_bytes(path, data)


def remove_stale_temp_files(directory: str | Path, *, older_than_s: float = 0) -> list[Path]:
    """Delete the temporary files atomic writes left in ``directory`` when killed mid-write.

    Only regular files whose whole name matches :data:`TEMP_NAME` (``.<name>.XXXXXXXX.tmp``) and
    that were last modified more than ``older_than_s`` seconds ago are removed; nothing else is
    touched, symbolic links included. Returns the removed files. A missing directory is empty.
    """
    root = Path(directory)
    cutoff = time.time() - older_than_s
    removed: list[Path] = []
    try:
        entries = list(os.scandir(root))
    except (FileNotFoundError, NotADirectoryError):
        return removed
    for entry in entries:
        if not TEMP_NAME.fullmatch(entry.name):
            continue
        try:
            info = entry.stat(follow_symlinks=False)
        except FileNotFoundError:
            continue
        if not stat.S_ISREG(info.st_mode) or info.st_mtime > cutoff:
            continue
        candidate = root / entry.name
        try:
            candidate.unlink()
        except FileNotFoundError:
            continue
        removed.append(candidate)
    return sorted(removed)


# --------------------------------------------------------------------------- reading


def mib(size: int) -> str:
    return f"{size / (1024 * 1024):.3g} MiB"


def read_bytes(
    path: str | Path,
    *,
    error: type[InputFileError] = InputFileError,
    max_bytes: int | None = None,
) -> bytes:
    """The bytes of a regular file of at most ``max_bytes``, or ``error`` naming the file.

    Devices, FIFOs and directories are refused (``/dev/zero`` would never end), and the read
    stops one byte past the cap, so a file that grows while being read cannot exceed it either.
    """
    max_bytes = MAX_FILE_BYTES if max_bytes is None else max_bytes
    target = Path(path)
    try:
        if not stat.S_ISREG(target.stat().st_mode):  # before open(): a FIFO would block it
            raise error(target, "", "is not a regular file")
        with open(target, "rb") as handle:
            info = os.fstat(handle.fileno())
            if not stat.S_ISREG(info.st_mode):
                raise error(target, "", "is not a regular file")
            if info.st_size > max_bytes:
                raise error(
                    target, "", f"is too large ({mib(info.st_size)}; at most {mib(max_bytes)})"
                )
            data = handle.read(max_bytes + 1)
    except OSError as exc:
        raise error(target, "", f"cannot be read ({exc.strerror or exc})") from exc
    if len(data) > max_bytes:
        raise error(target, "", f"is too large (more than {mib(max_bytes)})")
    return data


def gunzip(
    data: bytes,
    path: str | Path | None = None,
    *,
    error: type[InputFileError] = InputFileError,
    max_bytes: int | None = None,
) -> bytes:
    """Decompress gzip ``data`` incrementally, refusing output beyond ``max_bytes``.

    ``gzip.decompress`` would build the whole output first: a 285 KB file can expand to 800 MB.
    Concatenated members are joined (as ``gzip`` does); trailing zero padding is ignored.
    """
    max_bytes = MAX_FILE_BYTES if max_bytes is None else max_bytes
    out = bytearray()
    pending = data
    while True:
        inflater = zlib.decompressobj(16 + zlib.MAX_WBITS)
        try:
            while True:
                out += inflater.decompress(pending, max_bytes + 1 - len(out))
                if len(out) > max_bytes:
                    raise error(
                        path,
                        "",
                        f"decompresses to more than {mib(max_bytes)} (refused before the end)",
                    )
                pending = inflater.unconsumed_tail
                if not pending or inflater.eof:
                    break
        except zlib.error as exc:
            raise error(path, "", f"is not a valid gzip file ({exc})") from exc
        if not inflater.eof:
            raise error(path, "", "is not a complete gzip file (it ends early)")
        pending = inflater.unused_data
        if not pending.strip(b"\x00"):
            return bytes(out)
        if not pending.startswith(_GZIP_MAGIC):
            raise error(path, "", "is not a valid gzip file (data after the end of the stream)")


def json_depth(data: bytes | str) -> int:
    """How deep brackets nest in JSON text, outside strings (a linear scan, no recursion)."""
    raw = data.encode("utf-8", "surrogatepass") if isinstance(data, str) else data
    brackets = _JSON_STRING.sub(b'""', raw).translate(None, _NOT_BRACKETS)
    if not brackets:
        return 0
    codes = np.frombuffer(brackets, dtype=np.uint8)
    steps = np.where((codes == ord("[")) | (codes == ord("{")), 1, -1).astype(np.int32)
    return int(np.cumsum(steps).max())


class _DuplicateKeyError(ValueError):
    def __init__(self, key: str) -> None:
        super().__init__(key)
        self.key = key


def _unique_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    """Refuse ``{"a": 1, "a": 2}``: JSON allows it, but which value counts is anybody's guess."""
    result = dict(pairs)
    if len(result) != len(pairs):
        seen: set[str] = set()
        for key, _ in pairs:
            if key in seen:
                raise _DuplicateKeyError(key)
            seen.add(key)
    return result


def parse_json(
    data: bytes | str,
    path: str | Path | None = None,
    *,
    error: type[InputFileError] = InputFileError,
    max_depth: int | None = None,
) -> Any:
    """Parse JSON text (UTF-8, an optional BOM) nesting at most ``max_depth`` levels.

    Raises ``error`` naming ``path`` for text that is not UTF-8, not JSON, nested too deeply,
    repeats a key within one object or holds an integer too long to convert.
    """
    max_depth = MAX_JSON_DEPTH if max_depth is None else max_depth
    depth = json_depth(data)
    if depth > max_depth:
        raise error(path, "", f"nests JSON {depth} levels deep (at most {max_depth} are accepted)")
    if isinstance(data, bytes):
        try:
            text = data.decode("utf-8-sig")
        except UnicodeDecodeError as exc:
            raise error(path, "", f"is not UTF-8 text ({exc})") from exc
    else:
        text = data.removeprefix("\ufeff")
    try:
        return json.loads(text, object_pairs_hook=_unique_keys)
    except _DuplicateKeyError as exc:
        raise error(
            path, exc.key, "a key given once per object (it appears twice in one object)"
        ) from None
    except json.JSONDecodeError as exc:
        raise error(
            path, "", f"is not valid JSON (line {exc.lineno}, column {exc.colno}: {exc.msg})"
        ) from exc
    except RecursionError:  # the depth scan should make this unreachable; kept as a fallback
        raise error(path, "", "nests JSON too deeply") from None
    except ValueError as exc:  # Python refuses integers of more than 4,300 digits
        if "integer string conversion" in str(exc):
            raise error(path, "", "holds an integer of more than 4300 digits") from exc
        raise error(path, "", f"is not valid JSON ({exc})") from exc


def read_json(
    path: str | Path,
    *,
    error: type[InputFileError] = InputFileError,
    max_bytes: int | None = None,
    max_depth: int | None = None,
) -> Any:
    """Read a JSON file, transparently gunzipping ``*.gz`` (detected from the content).

    The file and its decompressed text are each at most ``max_bytes`` (default
    :data:`MAX_FILE_BYTES`) and nest at most ``max_depth`` levels (default
    :data:`MAX_JSON_DEPTH`). Any failure (missing file, truncated gzip, invalid JSON, too large or
    too deep) raises ``error`` naming the file, so callers never see a bare ``OSError``,
    ``JSONDecodeError`` or ``RecursionError``.
    """
    target = Path(path)
    raw = read_bytes(target, error=error, max_bytes=max_bytes)
    if raw[:2] == _GZIP_MAGIC:
        raw = gunzip(raw, target, error=error, max_bytes=max_bytes)
    return parse_json(raw, target, error=error, max_depth=max_depth)


def check_header(
    payload: Any,
    path: str | Path | None,
    *,
    schema: str,
    version: int,
    error: type[InputFileError],
    what: str,
) -> dict[str, Any]:
    """The payload of a versioned JSON file, or ``error`` naming the schema/version field."""
    if not isinstance(payload, dict):
        raise error(path, "", f"a JSON object ({what}), got {json_kind(payload)}")
    if payload.get("schema") != schema:
        raise error(path, "schema", f'"{schema}" (this is not {what})')
    found = payload.get("version")
    if type(found) is not int or found != version:  # true == 1 in Python, not in JSON
        raise error(path, "version", f"{version} (the file has {found!r})")
    return payload


def read_versioned_json(
    path: str | Path,
    *,
    schema: str,
    version: int,
    error: type[InputFileError],
    what: str,
) -> dict[str, Any]:
    """:func:`read_json` then :func:`check_header`: the payload of one of our versioned files."""
    return check_header(
        read_json(path, error=error), path, schema=schema, version=version, error=error, what=what
    )
