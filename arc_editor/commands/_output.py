"""Strict JSON for everything a command prints or writes for the user.

``json.dumps`` writes ``NaN`` and ``Infinity`` by default, which no other JSON reader accepts
(``jq``, JavaScript, most languages), and ``allow_nan=False`` raises ``ValueError`` instead —
a traceback. A failed trial's time or distance can be infinite and an empty statistic NaN, so
every command output goes through :func:`strict_json`: non-finite floats (also numpy scalars and
arrays, at any depth) become ``null``, and one warning line on stderr names the keys.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

MAX_NAMED_KEYS = 8
"""Key paths listed in the warning; the rest are counted (a whole path of NaN would be long)."""


def _key_path(prefix: str, key: object) -> str:
    return f"{prefix}.{key}" if prefix else str(key)


def strict_json(value: Any) -> tuple[Any, list[str]]:
    """A JSON-ready copy of ``value`` and the key paths (``trials[3].time_s``) set to ``None``.

    Non-finite floats become ``None``; numpy scalars and arrays become Python numbers and lists
    (so ``json.dumps`` accepts them); tuples become lists. Other values are kept as they are.
    """
    replaced: list[str] = []

    def clean(item: Any, where: str) -> Any:
        if isinstance(item, np.ndarray):
            item = item.tolist()
        elif isinstance(item, np.generic):
            item = item.item()
        if isinstance(item, float):
            if math.isfinite(item):
                return item
            replaced.append(where or "<value>")
            return None
        if isinstance(item, dict):
            return {k: clean(v, _key_path(where, k)) for k, v in item.items()}
        if isinstance(item, list | tuple):
            return [clean(v, f"{where}[{i}]") for i, v in enumerate(item)]
        return item

    return clean(value, ""), replaced


def warn_replaced(replaced: list[str], where: str | None = None) -> None:
    """One stderr line naming the keys :func:`strict_json` set to ``null`` (nothing if none)."""
    if not replaced:
        return
    shown = ", ".join(replaced[:MAX_NAMED_KEYS])
    if len(replaced) > MAX_NAMED_KEYS:
        shown += f" and {len(replaced) - MAX_NAMED_KEYS} more"
    place = f" in {where}" if where else ""
    print(
        f"arc-editor: warning: non-finite values written as null{place}: {shown}",
        file=sys.stderr,
    )


def dumps(payload: Any, *, indent: int | None = None, where: str | None = None) -> str:
    """Strict JSON text of ``payload`` (non-finite floats as ``null``, with the warning)."""
    clean, replaced = strict_json(payload)
    warn_replaced(replaced, where)
    return json.dumps(clean, indent=indent, allow_nan=False)


def print_json(payload: Any, *, indent: int | None = None) -> None:
    """Print ``payload`` as strict JSON on stdout (the ``--json`` output of a command)."""
    print(dumps(payload, indent=indent))


def write_json(path: str | Path, payload: Any, *, indent: int | None = 1) -> Path:
    """Write ``payload`` as strict JSON to ``path`` atomically (gzip for ``*.gz``)."""
    from arc_editor.fileio import atomic_write_json

    clean, replaced = strict_json(payload)
    warn_replaced(replaced, str(path))
    return atomic_write_json(path, clean, indent=indent)
