"""Small 3-vector helpers, cheaper than their numpy generics for single vectors."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

__all__ = ["cross3", "norm3"]


def cross3(u: NDArray[np.float64], v: NDArray[np.float64]) -> NDArray[np.float64]:
    """Cross product ``u x v`` of two ``(3,)`` vectors."""
    u0, u1, u2 = u.tolist()
    v0, v1, v2 = v.tolist()
    return np.array([u1 * v2 - u2 * v1, u2 * v0 - u0 * v2, u0 * v1 - u1 * v0])


def norm3(u: NDArray[np.float64]) -> float:
    """Euclidean norm of a ``(3,)`` vector."""
    return math.sqrt(float(u @ u))
