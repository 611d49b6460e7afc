"""Central finite differences, shared by the tests that check analytic derivatives.

One implementation so every gradient and Jacobian test measures the same thing the same way:
``(f(x + h·d) − f(x − h·d)) / 2h`` along a direction ``d``, and one such column per coordinate.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray


def central_difference(
    f: Callable[[NDArray[np.float64]], ArrayLike],
    x: ArrayLike,
    direction: ArrayLike,
    step: float,
) -> NDArray[np.float64]:
    """The derivative of ``f`` at ``x`` along ``direction`` (unnormalised), centrally."""
    x = np.asarray(x, dtype=float)
    offset = step * np.asarray(direction, dtype=float)
    return (np.asarray(f(x + offset)) - np.asarray(f(x - offset))) / (2 * step)


def central_jacobian(
    f: Callable[[NDArray[np.float64]], ArrayLike], x: ArrayLike, step: float
) -> NDArray[np.float64]:
    """∂f/∂x with one column per coordinate of the 1-D ``x``: shape ``f(x).shape + (len(x),)``.

    A scalar ``f`` gives its gradient, shape ``(len(x),)``.
    """
    x = np.asarray(x, dtype=float)
    return np.stack([central_difference(f, x, e, step) for e in np.eye(len(x))], axis=-1)
