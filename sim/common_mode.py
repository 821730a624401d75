"""Split correlated point errors into a common rigid motion and a per-point remainder.

An instrument's systematic error, or a robot's positioning error, is strongly correlated across
the points of one set: most of it moves the whole set almost rigidly. A rigid registration
absorbs that part into its estimate (it cannot tell it from the transform), so an estimator's
covariance needs it as one common-mode term, not as independent per-point scatter
(:func:`calib.registration.register`'s ``target_common_cov``). This module fits, for each sample
of an error field ``d_i`` at points ``x_i``, the small rigid motion that best explains it::

    d_i ~= phi x x_i + c        (least squares over the points, about the frame's origin)

and returns the second moments over the samples of ``(phi, c)`` (``(6, 6)``, rotation rad first,
then translation m) and of the remainder ``d_i - phi x x_i - c`` per point (``(N, 3, 3)``, m^2).
Second moments about zero, not about the mean: a fixed error (a gravity sag, a scale) is as
unknown to the estimator as a random one, so it belongs in the mean squared error it predicts.

:func:`map_common_to_target` carries a common motion of a registration's *source* frame into
its target frame (a common error of the source points moves the estimate like a common error of
the target points would). Units SI.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from calib import transforms as tf
from sim.errors import SimInputError

__all__ = ["map_common_to_target", "motion_carrier", "rigid_fit", "split_second_moments"]

Array = NDArray[np.float64]


def rigid_fit(points: ArrayLike, errors: ArrayLike) -> tuple[Array, Array]:
    """Least-squares small rigid motions of error samples.

    Args:
        points: ``(N, 3)`` the points the errors are at (any frame), m; ``N >= 3`` not collinear.
        errors: ``(M, N, 3)`` error samples (or ``(N, 3)`` one), m.

    Returns:
        ``(theta (M, 6), residual (M, N, 3))``: ``theta = (phi rad, c m)`` about the frame's
        origin, ``residual = d - phi x x - c``.

    Raises:
        ValueError: bad shapes, non-finite values, or points that do not fix a rotation.
    """
    x = np.asarray(points, dtype=np.float64)
    d = np.asarray(errors, dtype=np.float64)
    single = d.ndim == 2
    d = d[None] if single else d
    if x.ndim != 2 or x.shape[1] != 3 or x.shape[0] < 3 or d.shape[1:] != x.shape:
        raise SimInputError(
            f"points must be (N >= 3, 3) and errors (M, N, 3) in m, got {x.shape} and {d.shape}"
        )
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(d))):
        raise SimInputError("points and errors must be finite")
    m = x.mean(axis=0)
    xc = x - m
    # d_i = -[x_i]x phi + c_m on centred points: A (3N, 6) with blocks [-[x_i]x, I]
    a = np.concatenate([-tf.skew(xc), np.broadcast_to(np.eye(3), (len(x), 3, 3))], axis=2)
    a = a.reshape(-1, 6)
    if np.linalg.matrix_rank(a, tol=1e-9 * np.max(np.abs(a))) < 6:
        raise SimInputError("points are collinear or coincident: they do not fix a rigid motion")
    sol, *_ = np.linalg.lstsq(a, d.reshape(d.shape[0], -1).T, rcond=None)
    phi, c_m = sol[:3].T, sol[3:].T
    c = c_m - np.cross(phi, m)  # about the origin: phi x (x - m) + c_m = phi x x + c
    fitted = np.cross(phi[:, None, :], x[None]) + c[:, None, :]
    theta = np.concatenate([phi, c], axis=1)
    res = d - fitted
    return (theta[0], res[0]) if single else (theta, res)


def split_second_moments(
    points: ArrayLike, errors: ArrayLike, weights: ArrayLike | None = None
) -> tuple[Array, Array]:
    """``(per_point (N, 3, 3) m^2, common (6, 6))`` second moments of samples' two parts.

    Args:
        points: ``(N, 3)`` points, m.
        errors: ``(M, N, 3)`` samples of the error field there, m (e.g. a Monte Carlo over a
            prior), or columns of a Jacobian with ``weights`` their parameters' variances.
        weights: ``(M,)`` weight of each sample in the sums; default ``1 / M`` (a mean).
    """
    theta, res = rigid_fit(points, errors)
    m = theta.shape[0]
    w = np.full(m, 1.0 / m) if weights is None else np.asarray(weights, dtype=np.float64)
    if w.shape != (m,) or not np.all(np.isfinite(w)) or np.any(w < 0):
        raise SimInputError(f"weights must be {m} finite values >= 0, got {np.shape(weights)}")
    common = np.einsum("m,mi,mj->ij", w, theta, theta)
    per_point = np.einsum("m,mni,mnj->nij", w, res, res)
    return per_point, 0.5 * (common + common.T)


def motion_carrier(T_target_source: ArrayLike) -> Array:
    """``(6, 6)`` ``G = [[R, 0], [[t]x R, R]]``: a source-frame motion ``(phi, c)`` in the target.

    See :func:`map_common_to_target`.
    """
    T = np.asarray(T_target_source, dtype=np.float64)
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        raise SimInputError(f"T_target_source must be a finite (4, 4) transform, got {T.shape}")
    r, t = T[:3, :3], T[:3, 3]
    g = np.zeros((6, 6))
    g[:3, :3] = r
    g[3:, :3] = tf.skew(t) @ r
    g[3:, 3:] = r
    return g


def map_common_to_target(common_source: ArrayLike, T_target_source: ArrayLike) -> Array:
    """``(6, 6)`` a source frame's common motion seen as a motion of the target frame.

    Source points moved by ``x -> x + phi x x + c`` map under ``y = R x + t`` to
    ``y + (R phi) x y + (R c + t x R phi)``: ``theta_target = G theta_source`` with
    ``G = [[R, 0], [[t]x R, R]]``; returns ``G S G^T``.
    """
    s = np.asarray(common_source, dtype=np.float64)
    if s.shape != (6, 6):
        raise SimInputError(f"common_source must be a (6, 6) covariance, got {s.shape}")
    g = motion_carrier(T_target_source)
    out = g @ s @ g.T
    return 0.5 * (out + out.T)
