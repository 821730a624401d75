"""Wall-clock timing of repeated calls, shared by the benchmark modules (numbers to report only).

A call is timed with :func:`time.perf_counter_ns` around it, after ``warmup`` untimed calls
(caches, lazy imports, first-call allocation); the caller reports the median (and min/max) of
the ``repeats`` timed calls.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from scenarios.errors import ScenarioInputError

__all__ = ["time_calls"]


def time_calls(
    fn: Callable[[], Any], *, warmup: int, repeats: int
) -> tuple[NDArray[np.float64], Any]:
    """Call ``fn`` ``warmup`` times untimed, then ``repeats`` times timed.

    Args:
        fn: the call to time (no arguments).
        warmup: untimed calls first (>= 0).
        repeats: timed calls (>= 1).

    Returns:
        ``(ns, out)``: ``(repeats,)`` wall-clock durations in nanoseconds and the last call's
        return value.

    Raises:
        ValueError: ``warmup`` < 0 or ``repeats`` < 1.
    """
    if warmup < 0:
        raise ScenarioInputError(f"warmup must be >= 0 untimed calls, got {warmup}")
    if repeats < 1:
        raise ScenarioInputError(f"repeats must be >= 1 timed calls, got {repeats}")
    out = None
    for _ in range(warmup):
        out = fn()
    ns = np.empty(repeats)
    for i in range(repeats):
        t0 = time.perf_counter_ns()
        out = fn()
        ns[i] = time.perf_counter_ns() - t0
    return ns, out
