"""Checks of the teleoperation rates and time steps, shared by the loop, the headless runner,
the recorder and the solver: a rate of 0 used to be a ``ZeroDivisionError``, NaN slipped past
``rate <= 0`` and an infinite rate made the loop's period 0 (a busy loop)."""

from __future__ import annotations

import math
import numbers

from arc_editor.errors import ParameterError

MAX_RATE_HZ = 10_000.0
"""Fastest loop or recording rate. One IK step takes about a millisecond, so at 10 kHz every
deadline is already missed; a faster rate is a unit error (ms for Hz, say)."""


def check_rate(value: object, name: str = "rate_hz") -> float:
    """``value`` as a float in (0, :data:`MAX_RATE_HZ`] Hz, else :class:`ParameterError`."""
    if (
        isinstance(value, bool)
        or not isinstance(value, numbers.Real)
        or not math.isfinite(value)
        or not 0.0 < value <= MAX_RATE_HZ
    ):
        raise ParameterError(
            f"{name} must be a finite rate in (0, {MAX_RATE_HZ:g}] Hz (got {value!r})"
        )
    return float(value)


def check_time_step(value: object, name: str = "dt") -> float:
    """``value`` as a finite float > 0 s, else :class:`ParameterError`."""
    if (
        isinstance(value, bool)
        or not isinstance(value, numbers.Real)
        or not math.isfinite(value)
        or not value > 0.0
    ):
        raise ParameterError(f"{name} must be a finite time step > 0 s (got {value!r})")
    return float(value)
