"""Argparse ``type=`` functions for the numeric options of every command.

A bad number on the command line must stop at parsing with argparse's usage line and
``argument --NAME: …`` (exit status 2), not surface later as a traceback, a hang in a server
thread or an absurd allocation. Each function takes the option's text and returns the value or
raises :class:`argparse.ArgumentTypeError` saying what was expected; argparse adds the option name.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable

from arc_editor.validation import in_range

PORT_RANGE = (1, 65535)
"""TCP ports a server can bind (0 would mean "any free port", which ``serve`` does not offer)."""


def _integer(text: str) -> int:
    try:
        return int(text, 10)
    except ValueError:  # also the interpreter's limit on digits of a huge literal
        raise argparse.ArgumentTypeError(f"expected an integer (got {text!r})") from None


def _real(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number (got {text!r})") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number (got {text!r})")
    return value


def bounded_int(low: int | None = None, high: int | None = None) -> Callable[[str], int]:
    """An integer in ``[low, high]`` (either end open when ``None``)."""
    expected = in_range("an integer", low, high)

    def parse(text: str) -> int:
        value = _integer(text)
        if (low is not None and value < low) or (high is not None and value > high):
            raise argparse.ArgumentTypeError(f"expected {expected} (got {text!r})")
        return value

    parse.__name__ = "integer"
    return parse


def bounded_float(
    low: float | None = None,
    high: float | None = None,
    *,
    low_open: bool = False,
    unit: str = "",
) -> Callable[[str], float]:
    """A finite number in ``[low, high]`` (``(low, high]`` with ``low_open``)."""
    suffix = f" {unit}" if unit else ""
    expected = in_range("a finite number", low, high, exclusive_low=low_open) + suffix

    def parse(text: str) -> float:
        try:
            value = _real(text)
        except argparse.ArgumentTypeError:
            raise argparse.ArgumentTypeError(f"expected {expected} (got {text!r})") from None
        too_low = low is not None and (value <= low if low_open else value < low)
        if too_low or (high is not None and value > high):
            raise argparse.ArgumentTypeError(f"expected {expected} (got {text!r})")
        return value

    parse.__name__ = "number"
    return parse


port = bounded_int(*PORT_RANGE)
"""A TCP port, 1–65535."""

non_negative_int = bounded_int(0)
"""Seeds, frame indices: an integer ≥ 0."""

positive_int = bounded_int(1)
"""Trials, counts, repeats: an integer ≥ 1."""

random_seed = non_negative_int
"""A random seed: numpy's seed sequences take any integer ≥ 0."""

finite_float = bounded_float()
"""Any finite number (no ``nan``, ``inf``)."""

positive_float = bounded_float(0.0, low_open=True)
"""Rates, times, bandwidths: a finite number > 0."""

fraction = bounded_float(0.0, 1.0)
"""A fraction in [0, 1]."""


def fraction_list(text: str) -> list[float]:
    """``"0,0.2,1"`` → ``[0.0, 0.2, 1.0]``: comma-separated fractions in [0, 1], at least one."""
    items = [item.strip() for item in text.split(",")]
    if not any(items):
        raise argparse.ArgumentTypeError("expected comma-separated numbers in [0, 1] (got none)")
    values = []
    for item in items:
        try:
            values.append(fraction(item))
        except argparse.ArgumentTypeError:
            raise argparse.ArgumentTypeError(
                f"expected comma-separated numbers in [0, 1] (got {item!r} in {text!r})"
            ) from None
    return values
