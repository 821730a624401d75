"""Sanity checks of a kinematic identification: data scale, rank, reduced chi^2, changes.

Each check returns warning texts for a suspicious result and raises
:class:`~calib.identification.IdentificationError` where the result cannot be right (unless
``allow_implausible``, which turns those errors into warnings). The thresholds, and why:

* *Data scale* (before the fit): the RMS distance of the measured points from their centroid
  against that of the nominal model's predictions (both rigid-motion invariant, so any frame).
  A calibration corrects a nominal model that is right to a few mm on a metre-sized arm, so
  the ratio is 1 to a fraction of a percent. Outside ``[0.1, 10]`` it is an error (a unit slip:
  mm under a metre header gives 1000, metres under a mm header 0.001, inches 25.4); outside
  ``[0.98, 1.02]`` (2 % = 10 mm over a 0.5 m spread, several times the largest D-H error of a
  KR 5 class arm) a warning. The error needs the predictions to spread at least 10 mm (a few
  mm of model error then move the ratio by well under 2x), the warning 0.1 m; closer poses
  are left to the rank check.
* *Rank*: the analysed candidates' rank on the data against their rank on poses spread over
  the joint ranges (:func:`generic_rank`). Fewer means the poses do not excite some
  combinations (identical poses, one joint moving); those stay at their initial values.
* *Reduced chi^2* (GLS): plausible in ``[0.01, 1e4]``. Below: the residuals are less than a
  tenth of the stated sigma (a covariance in mm^2 on data in m gives ~1e-6). Above 1e4 the
  residuals exceed 100 sigma (a covariance in m^2 read as mm^2 gives ~1e6); errors the model
  does not have (a registration error, gravity deflection: 0.1-0.3 mm against a tracker's
  5-15 um, i.e. chi^2 100-900 as in the regional scenario) stay inside. With few degrees of
  freedom the band widens to the chi^2 quantiles 1e-6 and 1 - 1e-6. Unweighted fits: a
  residual sigma above 1 mm per coordinate (the paper's fits leave 0.05-0.08 mm in the
  regional scenario; a KR 5 class arm is repeatable to a few hundredths of a mm).
* *Parameter changes* (D-H lengths and the target offset; the base is relative to a start
  that may be the identity): a warning above 1 % of the robot's size (sum of the D-H lengths
  and the target offset; 21.6 mm for the KR 5 arc's 2.16 m) or above 1 deg, an error above
  25 % of its size (0.54 m for the KR 5). The testbench's error model draws 0.2 mm and
  0.02 deg per link (``sim.perturbation``, issue 2) and the regional scenario's identified
  changes are 0.3-3.8 mm and below 0.08 deg (seeds 0-2); arm calibrations in the literature
  report D-H corrections of the same order (tenths of a mm to a few mm, hundredths to tenths
  of a degree).
"""

from __future__ import annotations

import numpy as np
import scipy.stats
from numpy.typing import NDArray

from calib.identifiability import analyse, is_angle
from calib.identification.options import IdentificationError
from calib.kinematics import KinematicModel
from calib.units import MM_PER_M, to_deg, to_mm, to_rad

__all__ = [
    "change_warnings",
    "chi2_warnings",
    "generic_rank",
    "rank_warnings",
    "robot_size_m",
    "scale_finding",
    "scale_warnings",
]

Array = NDArray[np.float64]

SCALE_ERROR_BAND = (0.1, 10.0)
SCALE_WARNING_BAND = (0.98, 1.02)
SCALE_MIN_SPREAD_ERROR_M = 0.01
SCALE_MIN_SPREAD_WARNING_M = 0.1
CHI2_BAND = (0.01, 1e4)
UNWEIGHTED_SIGMA_MAX_M = 1e-3
CHANGE_WARN_FRACTION = 0.01
CHANGE_ERROR_FRACTION = 0.25
CHANGE_WARN_ANGLE_RAD = to_rad(1.0)
#: Reference poses of :func:`generic_rank` (per candidate parameter, and the seed).
_GENERIC_POSES_PER_PARAMETER = 3
_GENERIC_SEED = 20161


def robot_size_m(model: KinematicModel, target_offset: Array) -> float:
    """Sum of the D-H lengths ``|d_i| + |a_i|``, the tool and the target offset, m."""
    return float(
        np.sum(np.abs(model.dh[:, 1:3]))
        + np.linalg.norm(model.tool[:3, 3])
        + np.linalg.norm(target_offset)
    )


def _spread(p: Array) -> float:
    return float(np.sqrt(np.mean(np.sum((p - p.mean(axis=0)) ** 2, axis=1))))


def _fail(text: str, allow: bool) -> list[str]:
    if allow:
        return [text + " (allowed: allow_implausible=True)"]
    raise IdentificationError(text + "; pass allow_implausible=True only for a deliberate test")


def scale_finding(y: Array, predicted: Array) -> tuple[str, str] | None:
    """Measured points against the nominal predictions: spread ratio (module docstring).

    Args:
        y: ``(N, 3)`` measured points, m, any frame.
        predicted: ``(N, 3)`` the nominal model's predictions of them, m.

    Returns:
        ``("error", text)`` outside the error band (a unit slip), ``("warning", text)`` outside
        the warning band, else ``None``.
    """
    sp, sy = _spread(predicted), _spread(y)
    if sp < SCALE_MIN_SPREAD_ERROR_M:
        return None
    ratio = sy / sp
    text = (
        f"the measured points spread {sy:.4g} m (RMS about their centroid) where the nominal "
        f"model puts them within {sp:.4g} m, {ratio:.4g} times"
    )
    if not SCALE_ERROR_BAND[0] <= ratio <= SCALE_ERROR_BAND[1]:
        if 300 < ratio < 3000:
            hint = "looks like mm under a metre header (x_m): millimetre values read as metres"
        elif 1 / 3000 < ratio < 1 / 300:
            hint = "looks like metres under a mm header (x_mm): metre values read as mm"
        else:
            hint = "wrong length unit, wrong joint order or units, or the wrong robot model?"
        return "error", f"{text}: {hint}"
    if sp >= SCALE_MIN_SPREAD_WARNING_M and not (
        SCALE_WARNING_BAND[0] <= ratio <= SCALE_WARNING_BAND[1]
    ):
        return "warning", (
            f"{text}: a calibration corrects millimetres, not {abs(ratio - 1) * 100:.1f} % of "
            "the workspace; check the length unit, the joint angle units and the nominal model"
        )
    return None


def scale_warnings(y: Array, predicted: Array, *, allow: bool) -> list[str]:
    """:func:`scale_finding` as warnings; its error raised unless ``allow``."""
    found = scale_finding(y, predicted)
    if found is None:
        return []
    kind, text = found
    return _fail(text, allow) if kind == "error" else [text]


def generic_rank(
    model: KinematicModel, target_offset: Array, names: tuple[str, ...], rank_rtol: float
) -> int:
    """Rank of ``names`` on poses drawn uniformly over the joint ranges (fixed seed).

    ``3 p`` poses (at least 30) from ``numpy.random.default_rng(20161)``, the joint ranges
    clipped to ``[-pi, pi]``: what a well-spread pose set determines. The rank is structural
    (which axes are parallel, which lengths vanish), so it is cached on the model rounded to
    1 mm / 1 mrad.
    """
    key = (
        names,
        model.hayati,
        np.round(model.dh, 3).tobytes(),
        np.round(model.base, 3).tobytes(),
        np.round(model.tool, 3).tobytes(),
        np.round(model.joint_limits, 3).tobytes(),
        np.round(np.asarray(target_offset, dtype=float), 3).tobytes(),
        rank_rtol,
    )
    if key not in _GENERIC_CACHE:
        if len(_GENERIC_CACHE) >= 64:
            _GENERIC_CACHE.pop(next(iter(_GENERIC_CACHE)))
        _GENERIC_CACHE[key] = _generic_rank(model, target_offset, names, rank_rtol)
    return _GENERIC_CACHE[key]


_GENERIC_CACHE: dict[tuple, int] = {}


def _generic_rank(
    model: KinematicModel, target_offset: Array, names: tuple[str, ...], rank_rtol: float
) -> int:
    rng = np.random.default_rng(_GENERIC_SEED)
    lo = np.maximum(model.joint_limits[:, 0], -np.pi)
    hi = np.minimum(model.joint_limits[:, 1], np.pi)
    n = max(30, _GENERIC_POSES_PER_PARAMETER * len(names))
    q = lo + (hi - lo) * rng.random((n, model.n_joints))
    return analyse(model, q, target_offset, names, rank_rtol=rank_rtol).rank


def rank_warnings(
    rank: int, generic: int, n_candidates: int, unidentifiable: tuple[str, ...]
) -> list[str]:
    """A warning when the data determine fewer combinations than well-spread poses do."""
    if rank >= generic:
        return []
    return [
        f"rank deficiency: the poses determine {rank} parameter combinations of "
        f"{n_candidates} candidates where poses spread over the joint ranges determine "
        f"{generic}; {generic - rank} more stay at their initial values (removed: "
        f"{', '.join(unidentifiable)}). Identical or too similar poses, or joints that do not "
        "move: add poses that move every joint"
    ]


def chi2_warnings(red: float, dof: int, weighted: bool) -> list[str]:
    """Reduced chi^2 (GLS) or residual sigma (unweighted) outside its plausible band."""
    if not weighted:
        sigma = float(np.sqrt(max(red, 0.0)))
        if sigma > UNWEIGHTED_SIGMA_MAX_M:
            return [
                f"residual sigma {sigma * MM_PER_M:.3g} mm per coordinate after the fit (> "
                f"{to_mm(UNWEIGHTED_SIGMA_MAX_M):g} mm): the model does not fit the data; wrong "
                "units, wrong joint order or signs, or gross outliers (robust='huber')?"
            ]
        return []
    lo = min(CHI2_BAND[0], float(scipy.stats.chi2.ppf(1e-6, dof)) / dof)
    hi = max(CHI2_BAND[1], float(scipy.stats.chi2.ppf(1 - 1e-6, dof)) / dof)
    ratio = float(np.sqrt(max(red, 0.0)))
    if red < lo:
        return [
            f"reduced chi^2 {red:.3g} is far below 1 (plausible {lo:.3g} to {hi:.3g}): the "
            f"residuals are {ratio:.3g} times the stated measurement sigma; wrong units of the "
            "covariance (mm^2 on data in m)? The parameter std is too large by the same factor"
        ]
    if red > hi:
        return [
            f"reduced chi^2 {red:.4g} is far above 1 (plausible {lo:.3g} to {hi:.3g}): the "
            f"residuals are {ratio:.3g} times the stated measurement sigma; wrong units of the "
            "covariance (m^2 read as mm^2), gross outliers (robust='huber'), or an error the "
            "model does not have? The parameter std is too small by the same factor"
        ]
    return []


def _length_text(name: str, v0: float, v: float) -> str:
    return (
        f"identified {name} = {v * MM_PER_M:.6g} mm changed by {(v - v0) * MM_PER_M:.4g} mm from "
        f"{v0 * MM_PER_M:.6g} mm"
    )


def change_warnings(
    names: tuple[str, ...], v0: Array, v: Array, size_m: float, *, allow: bool
) -> list[str]:
    """Identified changes implausible for a robot of this size (module docstring)."""
    out: list[str] = []
    warn_len, err_len = CHANGE_WARN_FRACTION * size_m, CHANGE_ERROR_FRACTION * size_m
    for n, a, b in zip(names, v0, v, strict=True):
        if n.startswith("base_"):
            continue
        d = float(b - a)
        if is_angle(n):
            if abs(d) > CHANGE_WARN_ANGLE_RAD:
                out.append(
                    f"identified {n} changed by {to_deg(d):.4g} deg (more than "
                    f"{to_deg(CHANGE_WARN_ANGLE_RAD):g} deg; calibration corrections are a "
                    "few tenths of a degree): check the joint zero and sign conventions and "
                    "the angle unit"
                )
        elif abs(d) > err_len:
            hint = (
                "; looks like mm under a metre header (x_m)"
                if abs(a) > 1e-3 and 300 < abs(b / a) < 3000
                else ""
            )
            out += _fail(
                f"{_length_text(n, float(a), float(b))}: more than a quarter of this "
                f"robot's size ({size_m:.3f} m), not a calibration correction{hint}",
                allow,
            )
        elif abs(d) > warn_len:
            out.append(
                f"{_length_text(n, float(a), float(b))}: more than {to_mm(warn_len):.3g} mm (1 % "
                f"of this robot's size, {size_m:.3f} m; corrections are a few mm): check the "
                "length unit, the nominal model and the target offset"
            )
    return out
