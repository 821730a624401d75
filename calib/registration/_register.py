"""``register``: one rigid registration, checked, solved by its method and diagnosed.

The methods and the diagnostics are described in :mod:`calib.registration`.
"""

from __future__ import annotations

import math
import warnings
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from calib.registration import _diagnostics as _dg
from calib.registration import characteristic_line as _cl
from calib.registration import closed_form as _cf
from calib.registration._checks import (
    COLLINEAR_TOL,
    MirroredDataWarning,
    as_covariance,
    geometry,
    points_and_centroid,
)
from calib.registration._diagnostics import SuspiciousRegistrationWarning
from calib.registration._inputs import (
    _HUGE,
    _MIRROR_MSG,
    _TINY,
    _check_covariances_wanted,
    _check_method,
    _check_pair,
    _power_of_two_scale,
    _scaled_cov,
)
from calib.registration.ml import as_common_cov, ml_batch
from calib.registration.result import Registration

__all__ = ["register"]

Array = NDArray[np.float64]


def _solve(
    method: str,
    a: Array,
    b: Array,
    ca: Array,
    cb: Array,
    a_c: Array,
    b_c: Array,
    sa: Array | None,
    sb: Array | None,
    common: Array | None,
    collinear_tol: float,
    options: dict[str, Any],
    sum_sq: tuple[float, float] | None = None,
) -> tuple[Array, Array, Array | None, float | None, dict[str, Any], Any]:
    """One registration on points of sane magnitude: ``R, t, cov, chi2, details, geometry``.

    ``sum_sq`` is ``(|a_c|^2, |b_c|^2)`` if already computed (passed to :func:`geometry`).
    """
    geo = geometry(a_c, b_c, collinear_tol=collinear_tol, sum_sq=sum_sq)
    cov = chi2 = None
    details: dict[str, Any] = {}
    if method == "svd":
        r = _cf.svd_rotation(geo)
        t = cb - r @ ca
    elif method == "quaternion":
        r, eig = _cf.quaternion_rotation(a_c, b_c, geo.h)
        t = cb - r @ ca
        details["eigenvalues"] = eig
    elif method == "rodrigues":
        r, details = _cf.rodrigues_rotation(a_c, b_c, geo.h)
        t = cb - r @ ca
    elif method == "three_point":
        r, t, details = _cf.three_point_frames(a, b, a_c, **options)
    elif method == "characteristic_line":
        r, t, details = _cl.solve(a, b, a_c, b_c, ca, cb, frame=geo.u, sum_sq=geo.sa, **options)
    else:
        out = ml_batch(
            a[None],
            b[None],
            None if sa is None else sa[None],
            None if sb is None else sb[None],
            common_cov=common,
            **options,
        )
        r, t = out["rotation"][0], out["translation"][0]
        cov = out["covariance"][0]
        chi2 = None if out["chi2"] is None else float(out["chi2"][0])
        costs = out["costs"][0]
        details = {
            "iterations": int(out["iterations"][0]),
            "converged": bool(out["converged"][0]),
            "variance_factor_estimated": out["chi2"] is None,
            "costs": tuple(float(c) for c in costs[np.isfinite(costs)]),
            "step_costs": tuple(
                (float(x), float(y)) for x, y in out["step_costs"][0] if math.isfinite(x)
            ),
            "rejected_steps": int(out["rejected"][0]),
            "last_step": float(out["last_step"][0]),
        }
    return r, t, cov, chi2, details, geo


def _ml_message(details: dict[str, Any]) -> str:
    costs = details["costs"]
    return (
        f"ml: not converged in {details['iterations']} iterations ({details['rejected_steps']} "
        f"steps rejected for raising the cost, last accepted step {details['last_step']:.3g} "
        "in units of the cloud's spread); the result is the best point found, cost "
        f"{costs[-1]:.6g} against {costs[0]:.6g} at the closed-form start: raise max_iter or "
        "check the data"
    )


def _diagnose(
    geo: Any, n: int, rms_internal: float, rms: float, chi2: float | None, details: dict
) -> tuple[str, ...]:
    """The warnings of one registration (scale, residuals, ml convergence); fills ``details``."""
    sa, sb = geo.sa, geo.sb
    tr_ds = float(geo.s[0] + geo.s[1] + geo.d * geo.s[2])
    details["scale_ratio"] = math.sqrt(sb / sa)
    msgs = []
    msg = _dg.scale_message(tr_ds, sa, sb, n)
    if msg is not None:
        msgs.append(msg)
    frac = rms_internal / math.sqrt(sb / n)
    msg, ratio = _dg.residual_message(rms, frac, chi2, 3 * n - 6)
    if ratio is not None:
        details["residual_ratio"] = ratio
    if msg is not None:
        msgs.append(msg)
    if "converged" in details and not details["converged"]:
        msgs.append(_ml_message(details))
    return tuple(msgs)


def _solve_scaled(
    f: float,
    method: str,
    a: Array,
    b: Array,
    sa: Array | None,
    sb: Array | None,
    common: Array | None,
    collinear_tol: float,
    options: dict[str, Any],
) -> tuple[Array, Array, Array | None, float | None, dict[str, Any], Any]:
    """:func:`_solve` on the points scaled by ``f`` (a power of two: exact), scaled back.

    The covariances scale with the points (``f^2`` for squared lengths); the result's
    translation and covariance are returned in the caller's units, and ``details`` records
    ``internal_scale``.
    """
    a_s, b_s = a * f, b * f
    ca_s, cb_s = a_s.mean(axis=0), b_s.mean(axis=0)
    common_s = None
    if common is not None:
        common_s = common.copy()
        common_s[:3, 3:] *= f
        common_s[3:, :3] *= f
        common_s[3:, 3:] *= f * f
    r, t, cov, chi2, details, geo = _solve(
        method,
        a_s,
        b_s,
        ca_s,
        cb_s,
        a_s - ca_s,
        b_s - cb_s,
        _scaled_cov("source_cov", sa, f),
        _scaled_cov("target_cov", sb, f),
        common_s,
        collinear_tol,
        options,
    )
    t = t / f
    if cov is not None:
        cov = cov.copy()
        with np.errstate(over="ignore"):  # beyond double range: inf, as it should be
            cov[:3, 3:] /= f
            cov[3:, :3] /= f
            cov[3:, 3:] /= f
            cov[3:, 3:] /= f
    details["internal_scale"] = f
    return r, t, cov, chi2, details, geo


def _warn(
    geo: Any, n: int, rms_internal: float, rms: float, chi2: float | None, details: dict
) -> tuple[str, ...]:
    """Issue the registration's warnings (mirror, then :func:`_diagnose`'s) and return them.

    Called by :func:`register` only: ``stacklevel=3`` points at the line that called it.
    """
    warns: tuple[str, ...] = ()
    if geo.reflection:
        msg = _MIRROR_MSG.format(rms=rms)
        warns = (msg,)
        warnings.warn(msg, MirroredDataWarning, stacklevel=3)
    suspicious = _diagnose(geo, n, rms_internal, rms, chi2, details)
    for msg in suspicious:
        warnings.warn(msg, SuspiciousRegistrationWarning, stacklevel=3)
    return warns + suspicious


def register(
    source: ArrayLike,
    target: ArrayLike,
    method: str = "svd",
    *,
    source_cov: ArrayLike | None = None,
    target_cov: ArrayLike | None = None,
    target_common_cov: ArrayLike | None = None,
    **options: Any,
) -> Registration:
    """Rigid transform carrying ``source`` points onto corresponding ``target`` points.

    Args:
        source: ``(N, 3)`` points in the source frame (e.g. the tracker's), ``N >= 3``.
        target: ``(N, 3)`` the same physical points in the target frame (e.g. robot base).
        method: one of ``METHODS``.
        source_cov: ``ml`` only: covariance of the source points, a variance, a ``(3, 3)`` for
            all points or ``(N, 3, 3)`` one per point (m^2); None means exact. For a robot's
            nominal points this is the robot's own positioning error.
        target_cov: ``ml`` only: the same for the target points (independent per point).
        target_common_cov: ``ml`` only: the covariance of an error common to all target points,
            ``(3, 3)`` for a common translation (m^2) or ``(6, 6)`` for a common rigid motion of
            the target frame (rotation rad^2 first, then translation m^2), e.g. a camera rig's
            systematic error. It cannot change the estimate (see :mod:`calib.registration.ml`)
            and is added to ``covariance``.
        **options: ``collinear_tol`` (all methods, relative threshold on ``s2/s1`` of the
            cross-covariance, default 1e-12) and per method: ``characteristic_line``:
            ``lines``, ``translation_from``, ``min_line_fraction``, ``parallel_tol``;
            ``three_point``: ``indices``, ``tol``; ``ml``: ``max_iter``, ``tol``.

    Returns:
        A :class:`Registration` ``T_target_source``. For ``ml``, ``details`` holds
        ``iterations``, ``converged``, ``costs`` (the cost ``F`` at the start and after every
        iteration), ``step_costs`` (per accepted step, the cost before it and after it with the
        weights of its start: never higher, see :mod:`calib.registration.ml`),
        ``rejected_steps`` and ``last_step``; every method's
        ``details`` holds ``scale_ratio`` (RMS radius of the target cloud over the source's)
        and, with covariances, ``residual_ratio`` (``sqrt(chi2 / dof)``).

    Raises:
        ValueError: bad shapes, fewer than 3 points, NaN/inf, covariances that are not
            symmetric positive definite (or not representable at the points' magnitude),
            unknown method or option.
        DegenerateGeometryError: coincident or collinear points; for ``characteristic_line``
            parallel or too short lines.

    Warns:
        MirroredDataWarning: when the data are mirrored (also ``Registration.reflection``).
        SuspiciousRegistrationWarning: scale mismatch, residuals too large, ``ml`` not
            converged (each also a line of ``Registration.warnings``).
    """
    _check_method(method, options)
    a, ca = points_and_centroid("source", source)
    b, cb = points_and_centroid("target", target)
    _check_pair(a, b)
    n = a.shape[0]
    _check_covariances_wanted(method, source_cov, target_cov, target_common_cov)
    collinear_tol = options.pop("collinear_tol", COLLINEAR_TOL)
    sa = sb = common = None
    if method == "ml":
        sa = as_covariance("source_cov", source_cov, (n,))
        sb = as_covariance("target_cov", target_cov, (n,))
        common = as_common_cov(target_common_cov)
    a_c = a - ca
    b_c = b - cb
    ssa = float(np.vdot(a_c, a_c))
    ssb = float(np.vdot(b_c, b_c))
    f = 1.0
    if not (_TINY < ssa < _HUGE and _TINY < ssb < _HUGE):
        # Extreme magnitudes: solve on points scaled by a power of two (exact), then scale back.
        fin = [x for x in (a_c, b_c) if np.all(np.isfinite(x)) and np.any(x != 0)]
        f = _power_of_two_scale(*(fin or [a, b]))
        r, t, cov, chi2, details, geo = _solve_scaled(
            f, method, a, b, sa, sb, common, collinear_tol, options
        )
    else:
        r, t, cov, chi2, details, geo = _solve(
            method, a, b, ca, cb, a_c, b_c, sa, sb, common, collinear_tol, options, (ssa, ssb)
        )
    residuals = b - (a @ r.T + t)
    # sqrt(mean_i |r_i|^2): one dot product of the flattened residuals (equal to
    # np.mean(np.sum(r * r, axis=1)) up to the order of the additions).
    rms = math.sqrt(float(np.vdot(residuals, residuals)) / n)
    rms_internal = rms
    singular_values = geo.s
    if f != 1.0:
        rms_internal = math.sqrt(float(np.vdot(residuals * f, residuals * f)) / n)
        rms = rms_internal / f
        with np.errstate(over="ignore"):  # squared lengths beyond double range become inf
            singular_values = geo.s / f / f
    warns = _warn(geo, n, rms_internal, rms, chi2, details)
    transform = np.empty((4, 4))
    transform[:3, :3] = r
    transform[:3, 3] = t
    transform[3] = (0.0, 0.0, 0.0, 1.0)
    return Registration(
        transform=transform,
        rotation=r,
        translation=t,
        residuals=residuals,
        rms=rms,
        method=method,
        singular_values=singular_values,
        condition=float(geo.condition),
        reflection=bool(geo.reflection),
        covariance=cov,
        chi2=chi2,
        dof=3 * n - 6,
        details=details,
        warnings=warns,
    )
