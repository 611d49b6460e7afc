"""Atomic file writes and JSON helpers shared by every file format of the project.

A write goes to a temporary file in the same directory, is flushed and fsync'ed, then renamed over
the target: a crash at any moment leaves either the old file or the new one, never a torn file.
"""

from __future__ import annotations

import gzip
import json
import os
import tempfile
from pathlib import Path
from typing import Any

from arc_editor.errors import InputFileError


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
    return target


def atomic_write_json(path: str | Path, payload: Any, *, indent: int | None = 1) -> Path:
    """Serialise ``payload`` as JSON (gzip if the name ends in ``.gz``) and write it atomically."""
    text = json.dumps(payload, indent=indent, allow_nan=False)
    data = text.encode("utf-8") + b"\n"
    if str(path).endswith(".gz"):
        data = gzip.compress(data, mtime=0)
    return atomic_write_bytes(path, data)


def read_json(path: str | Path, *, error: type[InputFileError] = InputFileError) -> Any:
    """Read a JSON file, transparently gunzipping ``*.gz``.

    Any failure (missing file, truncated gzip, invalid JSON) raises ``error`` naming the file, so
    callers never see a bare ``OSError`` or ``JSONDecodeError``.
    """
    target = Path(path)
    try:
        raw = target.read_bytes()
    except OSError as exc:
        raise error(target, "", f"cannot be read ({exc.strerror or exc})") from exc
    if raw[:2] == b"\x1f\x8b":
        try:
            raw = gzip.decompress(raw)
        except (OSError, EOFError) as exc:
            raise error(target, "", f"is not a complete gzip file ({exc})") from exc
    try:
        return json.loads(raw.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise error(target, "", f"is not UTF-8 text ({exc})") from exc
    except json.JSONDecodeError as exc:
        raise error(
            target, "", f"is not valid JSON (line {exc.lineno}, column {exc.colno}: {exc.msg})"
        ) from exc


def check_header(
    payload: Any,
    path: str | Path,
    *,
    schema: str,
    version: int,
    error: type[InputFileError],
    what: str,
) -> dict[str, Any]:
    """The payload of a versioned JSON file, or ``error`` naming the schema/version field."""
    if not isinstance(payload, dict) or payload.get("schema") != schema:
        raise error(path, "schema", f'"{schema}" (this is not {what})')
    if payload.get("version") != version:
        raise error(path, "version", f"{version} (the file has {payload.get('version')!r})")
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
