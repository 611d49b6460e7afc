"""Compare scene-state snapshots with a float tolerance, reporting the first differing path."""

from __future__ import annotations

import math
from typing import Any


def differences(
    expected: Any, actual: Any, *, tolerance: float = 1e-5, path: str = ""
) -> list[str]:
    """Every place where ``actual`` differs from ``expected`` (floats within ``tolerance``)."""
    if isinstance(expected, dict) and isinstance(actual, dict):
        found = []
        for key in sorted(set(expected) | set(actual)):
            where = f"{path}.{key}" if path else str(key)
            if key not in actual:
                found.append(f"{where}: missing")
            elif key not in expected:
                found.append(f"{where}: unexpected")
            else:
                found += differences(expected[key], actual[key], tolerance=tolerance, path=where)
        return found
    if isinstance(expected, list) and isinstance(actual, list):
        if len(expected) != len(actual):
            return [f"{path}: length {len(actual)} != {len(expected)}"]
        found = []
        for index, (e, a) in enumerate(zip(expected, actual, strict=True)):
            found += differences(e, a, tolerance=tolerance, path=f"{path}[{index}]")
        return found
    numbers = (int, float)
    if (
        isinstance(expected, numbers)
        and isinstance(actual, numbers)
        and not isinstance(expected, bool)
        and not isinstance(actual, bool)
    ):
        if math.isclose(expected, actual, abs_tol=tolerance, rel_tol=0.0):
            return []
        return [f"{path}: {actual} != {expected}"]
    return [] if expected == actual else [f"{path}: {actual!r} != {expected!r}"]


def nodes_by_name(snapshot: dict[str, Any]) -> dict[str, Any]:
    return {node["name"]: node for node in snapshot["nodes"]}
