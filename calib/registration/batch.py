"""Many registrations at once: ``register_batch`` (vectorised for ``svd``, ``quaternion``, ``ml``).

The batch checks its inputs as :func:`calib.registration.register` does, scales coordinates by
a power of two where they are far from unit size, solves every problem of the batch in one
pass, and reports per problem the flags the single registration would warn about.
"""

from __future__ import annotations

import dataclasses
import warnings
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from calib import transforms as tf
from calib.registration import _diagnostics as _dg
from calib.registration import closed_form as _cf
from calib.registration._checks import (
    COLLINEAR_TOL,
    MirroredDataWarning,
    as_covariance,
    as_points,
    geometry,
)
from calib.registration._diagnostics import SuspiciousRegistrationWarning
from calib.registration._inputs import (
    _HUGE,
    _TINY,
    _check_covariances_wanted,
    _check_method,
    _check_pair,
    _power_of_two_scale,
    _scaled_cov,
)
from calib.registration._register import register
from calib.registration.ml import as_common_cov, ml_batch
from calib.registration.result import BatchRegistration

__all__ = ["register_batch"]

Array = NDArray[np.float64]


def register_batch(
    sources: ArrayLike,
    targets: ArrayLike,
    method: str = "svd",
    *,
    source_cov: ArrayLike | None = None,
    target_cov: ArrayLike | None = None,
    target_common_cov: ArrayLike | None = None,
    **options: Any,
) -> BatchRegistration:
    """Register ``B`` independent trials at once (Monte Carlo).

    ``svd``, ``quaternion`` and ``ml`` are vectorised over the trial axis; the other methods run
    :func:`register` per trial. The same checks as :func:`register` run on every trial; their
    findings are summarised (how many trials, the first one) in ``BatchRegistration.warnings``.

    Args:
        sources: ``(B, N, 3)`` source points per trial.
        targets: ``(B, N, 3)`` target points per trial.
        method: one of ``METHODS``.
        source_cov: ``ml`` only: a variance, ``(3, 3)``, ``(N, 3, 3)`` or ``(B, N, 3, 3)`` (m^2).
        target_cov: ``ml`` only: the same for the targets.
        target_common_cov: ``ml`` only: as for :func:`register`, the same for every trial.
        **options: as for :func:`register`.

    Returns:
        A :class:`BatchRegistration` with a leading trial axis.

    Raises:
        ValueError / DegenerateGeometryError: as :func:`register`, naming the trial.

    Warns:
        MirroredDataWarning: once, with the number of mirrored trials.
        SuspiciousRegistrationWarning: once per kind of finding, with the number of trials.
    """
    _check_method(method, options)
    a = as_points("sources", sources, batch=True)
    b = as_points("targets", targets, batch=True)
    _check_pair(a, b)
    _check_covariances_wanted(method, source_cov, target_cov, target_common_cov)
    nb, n, _ = a.shape
    sa = sb = common = None
    if method == "ml":
        sa = as_covariance("source_cov", source_cov, (nb, n))
        sb = as_covariance("target_cov", target_cov, (nb, n))
        common = as_common_cov(target_common_cov)
    with np.errstate(all="ignore"):  # overflow here is what the scaling below is for
        ssa = np.sum((a - a.mean(axis=1, keepdims=True)) ** 2, axis=(1, 2))
        ssb = np.sum((b - b.mean(axis=1, keepdims=True)) ** 2, axis=(1, 2))
    f = 1.0
    if not np.all((ssa > _TINY) & (ssa < _HUGE) & (ssb > _TINY) & (ssb < _HUGE)):
        f = _power_of_two_scale(a, b)
        a, b = a * f, b * f
        sa = _scaled_cov("source_cov", sa, f)
        sb = _scaled_cov("target_cov", sb, f)
        if common is not None:
            common = common.copy()
            common[:3, 3:] *= f
            common[3:, :3] *= f
            common[3:, 3:] *= f * f
    out, flags = _batch(method, a, b, sa, sb, common, options)
    if f != 1.0:
        out = _unscale_batch(out, f)
    if np.any(out.reflection):
        warnings.warn(
            f"{int(np.sum(out.reflection))} of {nb} trials look mirrored (a reflection fits far "
            "better than any rotation); check handedness and correspondence",
            MirroredDataWarning,
            stacklevel=2,
        )
    msgs = _batch_messages(flags, nb)
    for msg in msgs:
        warnings.warn(msg, SuspiciousRegistrationWarning, stacklevel=2)
    if msgs:
        out = dataclasses.replace(out, warnings=msgs)
    return out


_BATCH_TEXT = {
    "scale": "scale: {k} of {nb} trials have target and source clouds of different size (first: "
    "trial {i}, target/source RMS radius {ratio:.4g}): {hint}",
    "residuals": "residuals: {k} of {nb} trials have residuals larger than the covariance and "
    "model-error allowance (or, without covariances, 5 % of the cloud) explain (first: trial "
    "{i}): wrong correspondences or units?",
    "ml": "ml: {k} of {nb} trials did not converge (first: trial {i}); raise max_iter or check "
    "the data",
}


def _batch_messages(flags: dict[str, Array], nb: int) -> tuple[str, ...]:
    msgs = []
    for kind, text in _BATCH_TEXT.items():
        bad = flags[kind]
        if np.any(bad):
            i = int(np.argmax(bad))
            ratio = float(flags["ratio"][i])
            hint = _dg.unit_hint(ratio) or "mixed length units?"
            msgs.append(text.format(k=int(np.sum(bad)), nb=nb, i=i, ratio=ratio, hint=hint))
    return tuple(msgs)


def _unscale_batch(out: BatchRegistration, f: float) -> BatchRegistration:
    """Results of points scaled by ``f`` back in the caller's units (squared lengths may be inf)."""
    with np.errstate(over="ignore"):
        t = out.translations / f
        cov = None
        if out.covariance is not None:
            cov = out.covariance.copy()
            cov[:, :3, 3:] /= f
            cov[:, 3:, :3] /= f
            cov[:, 3:, 3:] /= f
            cov[:, 3:, 3:] /= f
        return dataclasses.replace(
            out,
            transforms=tf.homogeneous(out.rotations, t),
            translations=t,
            residuals=out.residuals / f,
            rms=out.rms / f,
            singular_values=out.singular_values / f / f,
            covariance=cov,
        )


def _batch_by_loop(
    method: str, a: Array, b: Array, options: dict[str, Any]
) -> tuple[BatchRegistration, dict[str, Array]]:
    """A method without a batched form: :func:`register` on each trial, its warnings as flags."""
    nb, n, _ = a.shape
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MirroredDataWarning)
        warnings.simplefilter("ignore", SuspiciousRegistrationWarning)
        regs = [register(a[i], b[i], method, **options) for i in range(nb)]
    out = BatchRegistration(
        transforms=np.stack([g.transform for g in regs]),
        rotations=np.stack([g.rotation for g in regs]),
        translations=np.stack([g.translation for g in regs]),
        residuals=np.stack([g.residuals for g in regs]),
        rms=np.array([g.rms for g in regs]),
        method=method,
        singular_values=np.stack([g.singular_values for g in regs]),
        condition=np.array([g.condition for g in regs]),
        reflection=np.array([g.reflection for g in regs]),
        dof=3 * n - 6,
        converged=np.ones(nb, dtype=bool),
    )
    flags = {
        "scale": np.array([any(w.startswith("scale:") for w in g.warnings) for g in regs]),
        "residuals": np.array([any(w.startswith("residuals") for w in g.warnings) for g in regs]),
        "ml": np.zeros(nb, dtype=bool),
        "ratio": np.array([g.details["scale_ratio"] for g in regs]),
    }
    return out, flags


def _batch(
    method: str,
    a: Array,
    b: Array,
    sa: Array | None,
    sb: Array | None,
    common: Array | None,
    options: dict[str, Any],
) -> tuple[BatchRegistration, dict[str, Array]]:
    """The batch on points of sane magnitude, and per-trial flags of the checks."""
    nb, n, _ = a.shape
    if method not in ("svd", "quaternion", "ml"):
        return _batch_by_loop(method, a, b, options)
    collinear_tol = options.pop("collinear_tol", COLLINEAR_TOL)
    ca = a.mean(axis=1)
    cb = b.mean(axis=1)
    a_c = a - ca[:, None]
    b_c = b - cb[:, None]
    geo = geometry(a_c, b_c, collinear_tol=collinear_tol)
    cov = chi2 = None
    converged = np.ones(nb, dtype=bool)
    if method == "svd":
        r = _cf.svd_rotation(geo)
        t = cb - np.einsum("bij,bj->bi", r, ca)
    elif method == "quaternion":
        r, _ = _cf.quaternion_rotation(a_c, b_c)
        t = cb - np.einsum("bij,bj->bi", r, ca)
    else:
        res = ml_batch(a, b, sa, sb, common_cov=common, **options)
        r, t, cov, chi2 = res["rotation"], res["translation"], res["covariance"], res["chi2"]
        converged = res["converged"]
    residuals = b - (np.einsum("bij,bnj->bni", r, a) + t[:, None])
    rms = np.sqrt(np.mean(np.sum(residuals * residuals, axis=-1), axis=-1))
    out = BatchRegistration(
        transforms=tf.homogeneous(r, t),
        rotations=r,
        translations=t,
        residuals=residuals,
        rms=rms,
        method=method,
        singular_values=geo.s,
        condition=geo.condition,
        reflection=geo.reflection,
        covariance=cov,
        chi2=chi2,
        dof=3 * n - 6,
        converged=converged,
    )
    tr_ds = geo.s[:, 0] + geo.s[:, 1] + geo.d * geo.s[:, 2]
    scale_bad, res_bad = _dg.batch_flags(tr_ds, geo.sa, geo.sb, rms, chi2, n)
    flags = {
        "scale": scale_bad,
        "residuals": res_bad,
        "ml": ~converged,
        "ratio": np.sqrt(geo.sb / geo.sa),
    }
    return out, flags
