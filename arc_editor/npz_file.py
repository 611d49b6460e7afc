"""Reading our NPZ archives without pickle and within bounds: the zip directory is checked before
:mod:`zipfile` builds anything, every member is a plain ``.npy`` array read with
``allow_pickle=False``, and any damage becomes the reader's named error."""

from __future__ import annotations

import io
import math
import struct
import zipfile
import zlib
from collections.abc import Collection
from pathlib import Path

import numpy as np

from arc_editor.errors import InputFileError
from arc_editor.fileio import MAX_FILE_BYTES, mib

NPZ_DIRECTORY_BYTES_PER_ARRAY = 1024
"""Central-directory bytes allowed per expected array (ours take ~66): :mod:`zipfile` builds an
object per entry before anything can be checked, so the directory is bounded first."""

_EOCD = b"PK\x05\x06"
_ZIP64_LOCATOR = b"PK\x06\x07"
_ARCHIVE_ERRORS = (
    zipfile.BadZipFile,
    zipfile.LargeZipFile,
    zlib.error,
    EOFError,
    OSError,
    ValueError,
    RuntimeError,  # an encrypted member
    NotImplementedError,  # an unsupported compression method
    struct.error,
    KeyError,
)


def _check_zip_directory(
    data: bytes, arrays: int, path: str | Path | None, error: type[InputFileError]
) -> None:
    """Refuse an archive whose central directory is far larger than ``arrays`` entries need."""
    end = data.rfind(_EOCD, max(0, len(data) - 22 - 0xFFFF))
    if end < 0 or len(data) < end + 22:
        raise error(path, "", "is not a ZIP/NPZ archive (no end-of-directory record)")
    directory_bytes = struct.unpack_from("<I", data, end + 12)[0]
    if end >= 20 and data[end - 20 : end - 16] == _ZIP64_LOCATOR:
        raise error(path, "", "is a ZIP64 archive (NPZ files of ARC Editor never are)")
    allowed = NPZ_DIRECTORY_BYTES_PER_ARRAY * (arrays + 16)
    if directory_bytes > allowed:
        raise error(
            path,
            "",
            f"has a {directory_bytes}-byte ZIP directory for {arrays} arrays (at most {allowed})",
        )


def _read_npy(
    archive: zipfile.ZipFile,
    info: zipfile.ZipInfo,
    path: str | Path | None,
    name: str,
    error: type[InputFileError],
) -> np.ndarray:
    """One ``.npy`` member, its header checked before numpy allocates what it declares."""
    with archive.open(info) as member:
        version = np.lib.format.read_magic(member)
        if version == (1, 0):
            shape, _, dtype = np.lib.format.read_array_header_1_0(member)
        elif version == (2, 0):
            shape, _, dtype = np.lib.format.read_array_header_2_0(member)
        else:
            raise error(path, name, f"an .npy array of format 1.0 or 2.0 (got {version})")
    if dtype.hasobject:
        raise error(path, name, "an array of numbers (object arrays are never loaded)")
    if any(n < 0 for n in shape) or math.prod(shape) * dtype.itemsize > info.file_size:
        raise error(path, name, f"an array its data can fill (the header declares {shape})")
    with archive.open(info) as member:
        return np.lib.format.read_array(member, allow_pickle=False)


def npz_arrays(
    data: bytes,
    path: str | Path | None,
    names: Collection[str],
    *,
    error: type[InputFileError] = InputFileError,
    max_bytes: int | None = None,
) -> dict[str, np.ndarray]:
    """The arrays ``names`` of NPZ bytes (as :func:`numpy.savez` writes them), never pickled.

    Bounded before allocating: the ZIP directory (by the number of arrays asked for), each
    member's and the total uncompressed size (``max_bytes``) and each array's declared shape (by
    its member's size). A missing array raises ``error`` naming it; a damaged archive (truncated,
    bad CRC, not a ZIP) raises ``error`` naming the file. Other members are not read.
    """
    max_bytes = MAX_FILE_BYTES if max_bytes is None else max_bytes
    _check_zip_directory(data, len(names), path, error)
    current = ""
    arrays: dict[str, np.ndarray] = {}
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as archive:
            members = {info.filename: info for info in archive.infolist()}
            total = 0
            for name in names:
                current = name
                info = members.get(f"{name}.npy")
                if info is None:
                    raise error(path, name, "an array of the archive (missing)")
                total += info.file_size
                if total > max_bytes:
                    raise error(path, name, f"arrays of at most {mib(max_bytes)} in all")
                arrays[name] = _read_npy(archive, info, path, name, error)
    except _ARCHIVE_ERRORS as exc:
        raise error(path, current, f"a readable NPZ archive ({type(exc).__name__}: {exc})") from exc
    return arrays
