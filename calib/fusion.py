"""Inverse-covariance fusion of points measured by several sensors in one frame.

For independent Gaussian estimates ``x_s`` with covariances ``C_s`` of one point, the minimum-
variance unbiased combination (best linear unbiased estimator; e.g. Bar-Shalom, Li and
Kirubarajan, *Estimation with Applications to Tracking and Navigation*, 2001, sec. 3.4) is::

    P = (sum_s C_s^-1)^-1,        x = P sum_s C_s^-1 x_s

``P`` is never larger than any single ``C_s`` in the Loewner order (so its trace is never larger
than the smaller input trace). The consistency of the inputs is checked with the weighted
scatter ``chi2 = sum_s (x_s - x)^T C_s^-1 (x_s - x)``, chi-square with ``3 (S - 1)`` degrees of
freedom when the covariances are right: a large value flags a registration error or a blunder.

Sensors must first be brought into one frame (``p' = R p + t``, ``C' = R C R^T``, see
:func:`to_frame`). A point that only some sensors saw keeps the fused value of those; a point no
sensor saw stays missing (NaN) with ``n_sources == 0``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from calib.errors import InvalidInputError

__all__ = ["Fusion", "fuse", "to_frame"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Fusion:
    """Fused points and diagnostics.

    Attributes:
        points: ``(N, 3)`` fused points, m (NaN where no sensor saw the point).
        cov: ``(N, 3, 3)`` fused covariance, m^2 (NaN where missing).
        valid: ``(N,)`` at least one source.
        n_sources: ``(N,)`` how many sensors contributed.
        sources: ``(N, S)`` which sensors contributed.
        chi2: ``(N,)`` weighted scatter of the inputs about the fused point (0 for one source).
        dof: ``(N,)`` its degrees of freedom, ``3 (n_sources - 1)``.
    """

    points: Array
    cov: Array
    valid: NDArray[np.bool_]
    n_sources: NDArray[np.int64]
    sources: NDArray[np.bool_]
    chi2: Array
    dof: NDArray[np.int64]


def to_frame(points: ArrayLike, cov: ArrayLike, T_target_source: ArrayLike) -> tuple[Array, Array]:
    """Carry points ``(N, 3)`` and covariances ``(N, 3, 3)`` into another frame.

    ``p' = R p + t`` and ``C' = R C R^T`` for ``T_target_source = [[R, t], [0, 1]]``. NaN rows
    stay NaN. The uncertainty of the transform itself is not added (pass it in ``cov`` if known).
    """
    p = np.asarray(points, dtype=np.float64)
    c = np.asarray(cov, dtype=np.float64)
    t = np.asarray(T_target_source, dtype=np.float64)
    if t.shape != (4, 4):
        raise InvalidInputError(f"T_target_source: expected a (4, 4) transform, got {t.shape}")
    if p.shape[-1] != 3 or c.shape != p.shape + (3,):
        raise InvalidInputError(
            f"points/cov: expected (N, 3) and (N, 3, 3), got {p.shape} and {c.shape}"
        )
    r = t[:3, :3]
    return p @ r.T + t[:3, 3], r @ c @ r.T


def _checked_inputs(
    points: Sequence[ArrayLike],
    covs: Sequence[ArrayLike],
    valid: Sequence[ArrayLike] | None,
    frames: Sequence[str] | None,
) -> tuple[list[Array], list[Array], list[Array]]:
    """:func:`fuse`'s inputs checked: the point stacks, covariance stacks and validity masks."""
    if len(points) == 0 or len(points) != len(covs):
        raise InvalidInputError(
            f"points/covs: need one covariance stack per point stack, got {len(points)} and "
            f"{len(covs)}"
        )
    if frames is not None:
        if len(frames) != len(points):
            raise InvalidInputError(f"frames: expected {len(points)} names, got {len(frames)}")
        for s_i, fr in enumerate(frames):
            if fr != frames[0]:
                raise InvalidInputError(
                    f"frames: points[{s_i}] are in frame {fr!r} but points[0] in {frames[0]!r}; "
                    "bring every sensor into one frame first (calib.fusion.to_frame with the "
                    "registered transform)"
                )
    ps = [np.atleast_2d(np.asarray(p, dtype=np.float64)) for p in points]
    cs = [np.asarray(c, dtype=np.float64).reshape(-1, 3, 3) for c in covs]
    n = ps[0].shape[0]
    for s, (p, c) in enumerate(zip(ps, cs, strict=True)):
        if p.shape != (n, 3) or c.shape != (n, 3, 3):
            raise InvalidInputError(
                f"points[{s}]/covs[{s}]: expected ({n}, 3) and ({n}, 3, 3) like sensor 0, "
                f"got {p.shape} and {c.shape}; bring every sensor to the same point list"
            )
    if valid is None:
        vs = [
            np.all(np.isfinite(p), axis=1) & np.all(np.isfinite(c), axis=(1, 2))
            for p, c in zip(ps, cs, strict=True)
        ]
    else:
        if len(valid) != len(ps):
            raise InvalidInputError(f"valid: expected {len(ps)} masks, got {len(valid)}")
        vs = [np.asarray(v, dtype=bool).reshape(-1) for v in valid]
        for s, v in enumerate(vs):
            if v.shape != (n,):
                raise InvalidInputError(f"valid[{s}]: expected shape ({n},), got {v.shape}")
            if not (np.all(np.isfinite(ps[s][v])) and np.all(np.isfinite(cs[s][v]))):
                raise InvalidInputError(
                    f"points[{s}]/covs[{s}]: NaN or inf in a row marked valid; mark it missing"
                )
    return ps, cs, vs


def fuse(
    points: Sequence[ArrayLike],
    covs: Sequence[ArrayLike],
    valid: Sequence[ArrayLike] | None = None,
    *,
    frames: Sequence[str] | None = None,
) -> Fusion:
    """Fuse ``S`` sensors' estimates of the same ``N`` points by inverse-covariance weighting.

    Args:
        points: ``S`` arrays ``(N, 3)`` in one common frame, m; rows of missing points may be NaN.
        covs: ``S`` arrays ``(N, 3, 3)``, m^2, symmetric positive definite where valid.
        valid: ``S`` arrays ``(N,)`` bool; default: rows whose point and covariance are finite.
        frames: optional frame name of each input (e.g. ``"base"``); all must be equal, so that
            points still in their sensor's own frame are refused rather than averaged.

    Returns:
        A :class:`Fusion`.

    Raises:
        ValueError: on mismatched shapes, on a valid row whose point or covariance is not finite,
            or on a covariance that is not positive definite.
    """
    ps, cs, vs = _checked_inputs(points, covs, valid, frames)
    n = ps[0].shape[0]
    src = np.stack(vs, axis=1)
    info = np.zeros((n, 3, 3))
    vec = np.zeros((n, 3))
    infos = []
    for s, (p, c, v) in enumerate(zip(ps, cs, vs, strict=True)):
        ci = np.zeros((n, 3, 3))
        if np.any(v):
            try:
                np.linalg.cholesky(c[v])
            except np.linalg.LinAlgError as exc:
                raise InvalidInputError(
                    f"covs[{s}]: a covariance is not positive definite; check its sigmas"
                ) from exc
            ci[v] = np.linalg.inv(c[v])
        infos.append(ci)
        info += ci
        vec += np.einsum("nij,nj->ni", ci, np.where(v[:, None], p, 0.0))
    n_src = src.sum(axis=1)
    ok = n_src > 0
    cov = np.full((n, 3, 3), np.nan)
    x = np.full((n, 3), np.nan)
    if np.any(ok):
        cov[ok] = np.linalg.inv(info[ok])
        cov[ok] = 0.5 * (cov[ok] + np.swapaxes(cov[ok], 1, 2))
        x[ok] = np.einsum("nij,nj->ni", cov[ok], vec[ok])
    chi2 = np.zeros(n)
    for p, ci, v in zip(ps, infos, vs, strict=True):
        d = np.where(v[:, None] & ok[:, None], p - np.where(ok[:, None], x, 0.0), 0.0)
        chi2 += np.einsum("ni,nij,nj->n", d, ci, d)
    chi2[~ok] = np.nan
    return Fusion(
        points=x,
        cov=cov,
        valid=ok,
        n_sources=n_src.astype(np.int64),
        sources=src,
        chi2=chi2,
        dof=np.maximum(3 * (n_src - 1), 0).astype(np.int64),
    )
