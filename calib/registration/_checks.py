"""Input validation and geometry diagnostics shared by every registration method.

All thresholds are relative (ratios of singular values or lengths), so the checks give the same
verdict whether the coordinates are in metres, millimetres or micrometres (see issue 3).

The cross-covariance of the centred point sets is ``H = sum_i a_i b_i^T`` with
``a_i = p_i - mean(p)`` (source) and ``b_i = q_i - mean(q)`` (target). Its singular values
``s1 >= s2 >= s3`` carry everything the rigid-registration problem can know about the geometry
(Arun, Huang & Blostein 1987; Umeyama 1991):

* ``s2 ~ 0``: the points are collinear; the rotation about the line is unobservable.
* ``s3 ~ 0``: the points are coplanar; the rotation is still unique, but ``det(H)`` is zero, so its
  sign cannot decide a reflection (Umeyama's guard uses ``det(U) det(V)`` instead).
* The isotropic normal matrix of the rotation, ``tr(S) I - S`` with ``S`` the scatter of the
  points, has eigenvalues ``s1+s2, s1+s3, s2+s3`` in the noise-free case; its condition number
  ``(s1+s2)/(s2+s3)`` is reported as the conditioning figure.
"""

from __future__ import annotations

import math
from typing import NamedTuple, NoReturn

import numpy as np
from numpy.typing import ArrayLike, NDArray

from calib.errors import InvalidInputError
from calib.registration._vec import eigvalsh as _eigvalsh
from calib.registration._vec import svd as _svd
from calib.registration._vec import svd_one as _svd_one
from calib.registration.errors import DegenerateGeometryError

__all__ = [
    "COLLINEAR_TOL",
    "Geometry",
    "MirroredDataWarning",
    "as_covariance",
    "as_points",
    "geometry",
    "points_and_centroid",
]

Array = NDArray[np.float64]

COLLINEAR_TOL = 1e-12
"""Relative threshold on ``s2/s1`` of the cross-covariance (a squared length ratio): points whose
width across their best line is below 1e-6 of their length are treated as collinear."""

_MIRROR_REL = 1e-10


class MirroredDataWarning(UserWarning):
    """A reflection fits the data much better than any rotation (handedness or correspondence)."""


def as_points(name: str, points: ArrayLike, *, batch: bool = False) -> Array:
    """Validate a point set: ``(N, 3)`` (or ``(B, N, 3)`` with ``batch``), finite, ``N >= 3``.

    Raises:
        ValueError: naming ``name`` and saying what was wrong.
    """
    try:
        p = np.asarray(points, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        _raise_unreadable(name, exc)
    want = 3 if batch else 2
    shape_txt = "(B, N, 3)" if batch else "(N, 3)"
    if p.ndim != want or p.shape[-1] != 3:
        _raise_bad_shape(name, shape_txt, p.shape)
    if p.shape[-2] < 3:
        _raise_too_few(name, p.shape[-2])
    if not np.isfinite(p).all():
        _raise_not_finite(name, p)
    return p


def _raise_unreadable(name: str, exc: Exception) -> NoReturn:
    raise InvalidInputError(f"{name}: cannot be read as a float array of points ({exc})") from None


def _raise_bad_shape(name: str, shape_txt: str, shape: tuple[int, ...]) -> NoReturn:
    raise InvalidInputError(
        f"{name}: expected shape {shape_txt} (corresponding 3-D points), got {shape}; "
        "stack the points row by row"
    )


def _raise_too_few(name: str, n: int) -> NoReturn:
    raise InvalidInputError(
        f"{name}: {n} points given; a rigid transform needs at least 3 "
        "non-collinear corresponding points"
    )


def _raise_not_finite(name: str, p: Array) -> None:
    bad = np.argwhere(~np.all(np.isfinite(p), axis=-1))
    raise InvalidInputError(
        f"{name}: contains NaN or inf at point index {bad[0].tolist()} "
        f"({len(bad)} bad rows); drop missing measurements before registering"
    )


def points_and_centroid(name: str, points: ArrayLike) -> tuple[Array, Array]:
    """:func:`as_points` for one ``(N, 3)`` set, also returning its centroid ``mean(p, axis=0)``.

    The same checks and messages as :func:`as_points`, in the same order; finiteness is read off
    one dot product ``p . p`` (a NaN or inf makes it non-finite; only then are the points checked
    one by one, as a sum of squares that merely overflowed is finite points). The dot product
    raises no floating-point warnings, so warnings come only from the column sums, where
    ``p.mean`` would give them. The centroid is bit-for-bit ``p.mean(axis=0)``.

    Raises:
        ValueError: naming ``name`` and saying what was wrong.
    """
    try:
        p = np.asarray(points, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        _raise_unreadable(name, exc)
    shape = p.shape
    if len(shape) != 2 or shape[1] != 3:
        _raise_bad_shape(name, "(N, 3)", shape)
    n = shape[0]
    if n < 3:
        _raise_too_few(name, n)
    if not math.isfinite(float(np.vdot(p, p))) and not np.isfinite(p).all():
        _raise_not_finite(name, p)
    return p, np.add.reduce(p, axis=0) / n  # p.mean's sum and division (and its warnings)


def as_covariance(name: str, cov: ArrayLike | None, shape: tuple[int, ...]) -> Array | None:
    """Validate covariances and broadcast them to ``shape + (3, 3)`` (m^2).

    Accepts a scalar variance (isotropic, same for all points), one ``(3, 3)`` matrix for all
    points, or one matrix per point (``(N, 3, 3)``, or ``(B, N, 3, 3)`` in a batch).

    Raises:
        ValueError: if the shape does not fit, a value is not finite, or a matrix is not
            symmetric positive definite.
    """
    if cov is None:
        return None
    c = np.asarray(cov, dtype=np.float64)
    if c.ndim == 0:
        if not np.isfinite(c) or c <= 0:
            raise InvalidInputError(
                f"{name}: a scalar covariance is a variance and must be finite and > 0, got {c}"
            )
        c = c * np.eye(3)
    if c.shape[-2:] != (3, 3):
        raise InvalidInputError(
            f"{name}: expected a variance, a (3, 3) matrix or one (3, 3) matrix per point "
            f"{shape + (3, 3)}, got shape {c.shape}"
        )
    try:
        c = np.broadcast_to(c, shape + (3, 3))
    except ValueError:
        raise InvalidInputError(
            f"{name}: shape {c.shape} does not match the points; expected (3, 3) or "
            f"{shape + (3, 3)}"
        ) from None
    if not np.all(np.isfinite(c)):
        raise InvalidInputError(f"{name}: contains NaN or inf; give finite covariances in m^2")
    scale = np.max(np.abs(c), axis=(-1, -2), keepdims=True)
    asym = np.abs(c - np.swapaxes(c, -1, -2)) > 1e-9 * scale
    if np.any(asym):
        idx = np.argwhere(np.any(asym, axis=(-1, -2)))[0].tolist()
        raise InvalidInputError(
            f"{name}: matrix at index {idx} is not symmetric; a covariance must equal its "
            "transpose (symmetrise it with (C + C.T) / 2)"
        )
    eig = _eigvalsh(c)
    bad = eig[..., 0] <= 1e-15 * np.maximum(eig[..., -1], 0.0)
    if np.any(bad | (eig[..., -1] <= 0)):
        idx = np.argwhere(bad | (eig[..., -1] <= 0))[0].tolist()
        raise InvalidInputError(
            f"{name}: matrix at index {idx} is not positive definite (eigenvalues "
            f"{np.array2string(eig[tuple(idx)], precision=3)}); every direction needs a "
            "non-zero variance"
        )
    return c


class Geometry(NamedTuple):
    """Cross-covariance SVD and derived diagnostics (leading batch axis optional).

    ``h`` is the cross-covariance ``H = A^T B`` itself (``U S V^T = H``), kept so that methods
    that need it (Horn's matrix, the Cayley moments) do not form it again. For a single problem
    ``d``, ``condition`` and ``reflection`` are Python ``float``/``float``/``bool``; with a batch
    axis they are arrays. ``sa`` and ``sb`` are ``sum_i |a_i|^2`` of the centred source and
    ``sum_i |b_i|^2`` of the centred target (squared length unit, ``float(np.vdot(A, A))``) for a
    single problem; with a batch axis they are ``(B,)`` arrays.
    """

    u: Array
    s: Array
    vt: Array
    d: Array | float
    condition: Array | float
    reflection: Array | bool
    h: Array | None = None
    sa: Array | float | None = None
    sb: Array | float | None = None


def _det3(m: Array) -> float:
    (a, b, c), (d, e, f), (g, h, i) = m.tolist()
    return a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)


def _fmt(s: Array) -> str:
    return ", ".join(f"{v:.3g}" for v in s)


def geometry(
    a_c: Array,
    b_c: Array,
    *,
    collinear_tol: float = COLLINEAR_TOL,
    label: str = "",
    sum_sq: tuple[float, float] | None = None,
) -> Geometry:
    """SVD of ``H = A^T B`` for centred sets ``A``, ``B`` (``(..., N, 3)``) with degeneracy checks.

    ``d = sign(det U det V)`` (Umeyama 1991, eq. 39-43) is -1 where the unconstrained least-squares
    optimum is a reflection. ``reflection`` is set only when that reflection is significant: the
    reflection's residual sum of squares ``SSE_r = |A|^2 + |B|^2 - 2(s1+s2+s3)`` is more than ten
    times smaller than the best rotation's, ``SSE_r + 4 s3`` (coplanar or noisy data, where the
    sign of ``det U det V`` is chance, are not flagged).

    ``sum_sq``: for a single problem, ``(|A|^2, |B|^2)`` if the caller has them
    (``float(np.vdot(A, A))``, ``float(np.vdot(B, B))``); computed when None.

    Raises:
        DegenerateGeometryError: if the points coincide or are collinear.
    """
    if not (0.0 < collinear_tol < 1.0):
        raise InvalidInputError(f"collinear_tol: must be in (0, 1), got {collinear_tol}")
    if a_c.ndim == 2:  # single registration: scalar arithmetic is several times faster
        h = a_c.T @ b_c
        if sum_sq is None:
            sum_sq = (float(np.vdot(a_c, a_c)), float(np.vdot(b_c, b_c)))
        sa_f, sb_f = sum_sq
        # Finite sums of squares bound every entry of H (and its partial sums, Cauchy-Schwarz):
        # then H is finite and LAPACK can be called directly.
        if math.isfinite(sa_f) and math.isfinite(sb_f):
            u, s, vt = _svd_one(h)
        else:
            u, s, vt = _svd(h)
        s1, s2, s3 = s.tolist()
        ok = s1 > 1e-24 * max(sa_f, sb_f) and sa_f > 0 and sb_f > 0
        if ok and s2 > collinear_tol * s1:
            neg = (_det3(u) < 0) != (_det3(vt) < 0)
            sse_ref = max(sa_f + sb_f - 2.0 * (s1 + s2 + s3), 0.0)
            refl = neg and s3 > _MIRROR_REL * s1 and 4.0 * s3 > 9.0 * sse_ref
            return Geometry(  # scalars as Python numbers: callers read them as float/bool
                u=u,
                s=s,
                vt=vt,
                d=-1.0 if neg else 1.0,
                condition=(s1 + s2) / (s2 + s3),
                reflection=bool(refl),
                h=h,
                sa=sa_f,
                sb=sb_f,
            )
    else:
        h = np.swapaxes(a_c, -1, -2) @ b_c
        u, s, vt = _svd(h)
    where = f" ({label})" if label else ""
    sa = np.sum(a_c * a_c, axis=(-1, -2))
    sb = np.sum(b_c * b_c, axis=(-1, -2))
    bad_c = ~(s[..., 0] > 1e-24 * np.maximum(sa, sb)) | ~(sa > 0) | ~(sb > 0)
    bad_l = s[..., 1] <= collinear_tol * s[..., 0]
    if np.any(bad_c | bad_l):
        idx = np.argwhere(np.atleast_1d(bad_c | bad_l))[0][0]
        src = np.linalg.svd(np.atleast_3d(a_c).reshape(-1, *a_c.shape[-2:])[idx], compute_uv=False)
        tgt = np.linalg.svd(np.atleast_3d(b_c).reshape(-1, *b_c.shape[-2:])[idx], compute_uv=False)
        trial = f" in trial {idx}" if a_c.ndim == 3 else ""
        if np.atleast_1d(bad_c)[idx]:
            raise DegenerateGeometryError(
                f"points coincide{trial}{where} (singular values of the centred source "
                f"{_fmt(src)}, target {_fmt(tgt)}): no rotation can be determined; give at least "
                "3 distinct, non-collinear points"
            )
        raise DegenerateGeometryError(
            f"points are collinear{trial}{where} (singular values of the centred source "
            f"{_fmt(src)}, target {_fmt(tgt)}; cross-covariance {_fmt(np.atleast_2d(s)[idx])}): "
            "rotation about the line is unobservable; add a point off the line"
        )
    dets = np.linalg.det(np.stack([u, vt]))
    d = np.where(dets[0] * dets[1] < 0, -1.0, 1.0)
    sse_ref = np.maximum(sa + sb - 2.0 * np.sum(s, axis=-1), 0.0)
    reflection = (d < 0) & (s[..., 2] > _MIRROR_REL * s[..., 0]) & (4.0 * s[..., 2] > 9.0 * sse_ref)
    condition = (s[..., 0] + s[..., 1]) / (s[..., 1] + s[..., 2])  # s2 > 0 checked above
    return Geometry(
        u=u, s=s, vt=vt, d=d, condition=condition, reflection=reflection, h=h, sa=sa, sb=sb
    )
