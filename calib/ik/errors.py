"""The inverse kinematics' errors: a target out of reach, a solution only in another configuration.

:func:`_raise_unreachable` words the error for the first target that no seed brought below the
tolerance (:mod:`calib.ik`, "Unreachable targets").
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from calib.errors import CalibError
from calib.ik._configuration import CONFIGURATION_NAMES
from calib.units import MDEG_PER_DEG, MM_PER_M, UM_PER_M, to_deg, to_mm

__all__ = ["ConfigurationFlipError", "UnreachableTargetError"]

Array = NDArray[np.float64]

#: Both errors are public in :mod:`calib.ik`, where users import them from; they keep that home
#: in tracebacks and pickles.
_HOME = "calib.ik"


class UnreachableTargetError(CalibError, ValueError):
    """A target lies outside the reach of the arm (within its joint limits).

    Attributes:
        index: index of the first unreachable target.
        position_m: ``(3,)`` its position, m (reference frame).
        distance_m: estimated distance outside the reach, m (converged residual).
        rotation_error_rad: remaining rotation error, rad (0 for position-only targets).
        indices: indices of all unreachable targets.
    """

    __module__ = _HOME

    def __init__(
        self,
        message: str,
        *,
        index: int,
        position_m: Array,
        distance_m: float,
        rotation_error_rad: float,
        indices: tuple[int, ...],
    ) -> None:
        super().__init__(message)
        self.index = index
        self.position_m = position_m
        self.distance_m = distance_m
        self.rotation_error_rad = rotation_error_rad
        self.indices = indices


class ConfigurationFlipError(CalibError, ValueError):
    """A solution exists only in another arm configuration than the reference (seed).

    Attributes:
        index: index of the first flipped target.
        flipped: names of the indicators that flipped (``shoulder``, ``elbow``, ``wrist``).
        indices: indices of all flipped targets.
    """

    __module__ = _HOME

    def __init__(
        self, message: str, *, index: int, flipped: tuple[str, ...], indices: tuple[int, ...]
    ) -> None:
        super().__init__(message)
        self.index = index
        self.flipped = flipped
        self.indices = indices


def _mm(p: Array) -> str:
    return "(" + ", ".join(f"{v * MM_PER_M:.3f}" for v in p) + ")"


def _raise_unreachable(
    pos: Array,
    perr: Array,
    rerr: Array,
    conv: Array,
    oriented: bool,
    tol: float,
    iters: Array,
    gap: Array,
) -> None:
    bad = np.flatnonzero(~conv)
    k = int(bad[0])
    more = f"; {bad.size} of {conv.size} targets unreachable (indices {bad[:10].tolist()}" + (
        ", ...)" if bad.size > 10 else ")"
    )
    if perr[k] < 1e-5 and rerr[k] < 1e-5:
        # Almost there: slow (linear) convergence at a singular Jacobian, not out of reach.
        what = (
            f"was not reached to tol = {tol:.1e}: the residual stalled at "
            f"{perr[k] * UM_PER_M:.4f} um"
            + (f" and {to_deg(rerr[k]) * MDEG_PER_DEG:.4f} mdeg" if oriented else "")
            + f" after {int(iters[k])} iterations, so it lies at most {perr[k] * MM_PER_M:.6f} mm "
            "outside the reach (a kinematic singularity slows the convergence there)"
        )
        fix = "Move the target away from the singularity, or raise tol or max_iter"
    else:
        extra = f" and {to_deg(rerr[k]):.4f} deg from the wanted orientation" if oriented else ""
        what = (
            f"is unreachable: it lies {to_mm(perr[k]):.3f} mm outside the reach of the arm within "
            f"its joint limits{extra} (closest point found by least squares)"
        )
        if gap[k] > 1e-9:
            what += (
                f"; its wrist centre lies at least {gap[k] * MM_PER_M:.3f} mm outside the shell "
                "that the links can reach, whatever the joint limits"
            )
        fix = "Move the target inside the workspace or relax enforce_limits"
    raise UnreachableTargetError(
        f"target {k} at {_mm(pos[k])} mm {what}{more}. {fix}",
        index=k,
        position_m=pos[k].copy(),
        distance_m=float(perr[k]),
        rotation_error_rad=float(rerr[k]),
        indices=tuple(int(i) for i in bad),
    )


def _raise_flipped(pos: Array, cfg: Array, ref: Array, flipped: Array) -> None:
    """:class:`ConfigurationFlipError` for the first target reached only flipped."""
    k = int(np.flatnonzero(flipped)[0])
    names = tuple(CONFIGURATION_NAMES[i] for i in range(3) if ref[i] != 0 and cfg[k, i] == -ref[i])
    raise ConfigurationFlipError(
        f"target {k} at {_mm(pos[k])} mm is reached only with the {'/'.join(names)} flipped "
        f"relative to the seed (reference signs shoulder/elbow/wrist {tuple(ref.tolist())}, "
        f"solution {tuple(cfg[k].tolist())}); {int(flipped.sum())} of {flipped.size} targets "
        "flipped. Move the target, give a seed in the wanted configuration near it, or pass "
        "on_flip='report'",
        index=k,
        flipped=names,
        indices=tuple(int(i) for i in np.flatnonzero(flipped)),
    )
