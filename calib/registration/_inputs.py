"""The registration's inputs: the method table, its options and the checks every method shares.

``METHODS`` and the options each method accepts, the checks of a (source, target) pair and of
covariances given to a method that does not use them, and the exact power-of-two scaling that
keeps the cross-covariance inside double precision for coordinates far from unit size.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from calib.errors import InvalidInputError

Array = NDArray[np.float64]

METHODS: tuple[str, ...] = (
    "characteristic_line",
    "three_point",
    "rodrigues",
    "svd",
    "quaternion",
    "ml",
)

_OPTIONS: dict[str, frozenset[str]] = {
    "characteristic_line": frozenset(
        {"lines", "translation_from", "min_line_fraction", "parallel_tol"}
    ),
    "three_point": frozenset({"indices", "tol"}),
    "rodrigues": frozenset(),
    "svd": frozenset(),
    "quaternion": frozenset(),
    "ml": frozenset({"max_iter", "tol"}),
}
_COMMON = frozenset({"collinear_tol"})

_MIRROR_MSG = (
    "mirrored data: a reflection fits far better than any rotation (Umeyama det(U)det(V) = -1, "
    "rotation residual RMS {rms:.3g}); check the handedness of the frames and the point "
    "correspondence"
)


def _check_method(method: str, options: dict[str, Any]) -> None:
    if method not in _OPTIONS:
        raise InvalidInputError(f"method: unknown {method!r}; choose one of {', '.join(METHODS)}")
    if not options:
        return
    extra = set(options) - _OPTIONS[method] - _COMMON
    if extra:
        allowed = sorted(_OPTIONS[method] | _COMMON)
        raise InvalidInputError(
            f"options: {sorted(extra)} not understood by method {method!r}; it accepts {allowed}"
        )


def _check_pair(a: Array, b: Array) -> None:
    if a.shape != b.shape:
        raise InvalidInputError(
            f"source and target: shapes differ ({a.shape} vs {b.shape}); give the same number "
            "of corresponding points in the same order"
        )


def _check_covariances_wanted(
    method: str, source_cov: object, target_cov: object, common: object = None
) -> None:
    if method != "ml" and (source_cov is not None or target_cov is not None or common is not None):
        raise InvalidInputError(
            f"source_cov/target_cov/target_common_cov: used only by method='ml'; method "
            f"{method!r} weights all points equally (drop the covariances or use method='ml')"
        )


# Sums of squares of the centred coordinates outside (_TINY, _HUGE) mean products of coordinates
# could overflow or underflow in the cross-covariance: the points are then scaled by a power of
# two (exact) before solving, and the results scaled back.
_TINY = 1e-200
_HUGE = 1e200


def _power_of_two_scale(*arrays: Array) -> float:
    """A power of two ``f`` that brings the largest finite magnitude in ``arrays`` near 1."""
    m = max(float(np.max(np.abs(x))) for x in arrays)
    return math.ldexp(1.0, -math.frexp(m)[1])


def _scaled_cov(name: str, cov: Array | None, f: float) -> Array | None:
    if cov is None:
        return None
    out = cov * f * f  # (f * f could underflow)
    if not np.all(np.isfinite(out)) or np.any(np.linalg.eigvalsh(out)[..., 0] <= 0):
        raise InvalidInputError(
            f"{name}: with coordinates of magnitude ~{1 / f:.0e} the covariances (largest "
            f"{float(np.max(np.abs(cov))):.3g}) fall outside double precision once the points "
            "are scaled to unit size; give points and covariances in a length unit where both "
            "fit"
        )
    return out
