"""Maximum-likelihood rigid registration with anisotropic per-point covariance in both sets.

Model (errors in variables): the true source points ``x_i`` map to ``y_i = R x_i + t``; we observe
``a_i = x_i + e_i``, ``e_i ~ N(0, S_a,i)`` and ``b_i = y_i + f_i + g(y_i)``, ``f_i ~ N(0, S_b,i)``
independent per point and ``g(y) = [phi]x y + c`` an optional common-mode error of the whole
target frame (a small rigid motion ``(phi, c) ~ N(0, S_common)``, e.g. a camera rig's systematic
error). Eliminating ``x_i`` exactly (the model is linear in it) leaves the profile negative
log-likelihood (Ohta & Kanatani 1998; Matei & Meer 1999), the cost minimised here::

    F(R, t) = sum_i r_i^T W_i r_i,   r_i = b_i - R a_i - t,   W_i = (S_b,i + R S_a,i R^T)^-1

The common-mode part does not enter ``F``: ``g`` lies exactly in the span of the transform's own
Jacobian (a rigid motion of the target frame is a change of ``(R, t)``), so the generalised
least-squares estimate with the full, correlated covariance equals the one without it, and
``S_common`` only adds ``G S_common G^T`` to the covariance of the result (see
:func:`add_common_mode`).

``F`` is minimised by Levenberg-Marquardt on SO(3) x R^3 with the update ``R <- exp([w]x) R``,
``t <- t + dt``. With ``J_i = d r_i / d(w, t) = [[R a_i]x, -I]``, each step solves
``(N + lambda diag(N)) delta = -g`` with ``N = sum J^T W J`` and ``g = sum J^T W r``; ``W_i`` is
re-evaluated at every iterate (its own derivative is a second-order term in the noise and is
dropped: with noise 100 times a tracker's the fixed point was 0.4 % of a standard deviation from
the exact minimiser of ``F``, and the effect scales with the noise). Step control: a step from
``x_k`` is accepted only if it does not raise the cost with the weights of ``x_k``,
``F_k(x) = sum r_i(x)^T W_i(x_k) r_i(x)`` (``F_k(x_k) = F(x_k)``; beyond ``F_k``'s rounding
error); then ``lambda`` shrinks tenfold (to 0 below 1e-9), else it grows tenfold (from 1e-3) and
the step is retried. ``lambda`` starts at 0, so on well-behaved data every step is the plain
Gauss-Newton step and the result is the same fixed point as before step control. Where ``S_a``
is zero (or isotropic) ``W`` does not depend on ``R`` and ``F_k = F``, so ``F`` itself never
increases; otherwise ``F`` may move between iterates by the dropped second-order term, and a
final safeguard returns the start if the end point's ``F`` were above it. The start is the SVD
solution of the points weighted by ``w_i = 3 / tr(S_b,i + S_a,i)``. The arithmetic runs on
coordinates centred at the weighted centroids and scaled to unit spread (unit independence).

At the optimum, the first-order covariance of ``(w, t)`` is ``N^-1`` and ``F`` is chi-square
distributed with ``3N - 6`` degrees of freedom when the covariances are right. With
``S_a = S_b = s^2 I`` every ``W_i`` is the same scalar and the optimum is the SVD solution.

Everything is vectorised over a leading batch axis for Monte Carlo studies.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from calib import transforms as tf
from calib.errors import InvalidInputError
from calib.registration._vec import inv, solve_stack, svd
from calib.transforms import skew

__all__ = ["add_common_mode", "as_common_cov", "ml_batch"]

Array = NDArray[np.float64]


def _weighted_svd(a: Array, b: Array, w: Array) -> Array:
    h = np.einsum("bn,bni,bnj->bij", w, a, b)
    u, _, vt = svd(h)
    d = np.sign(np.linalg.det(u) * np.linalg.det(vt))
    d = np.where(d == 0, 1.0, d)
    v = np.swapaxes(vt, -1, -2).copy()
    v[..., :, 2] *= d[..., None]
    return v @ np.swapaxes(u, -1, -2)


_LAMBDA_START = 1e-3
_LAMBDA_MIN = 1e-9
_LAMBDA_MAX = 1e16
_DECREMENT_TOL = 1e-12
_EPS = float(np.finfo(np.float64).eps)


def as_common_cov(cov: object) -> Array | None:
    """Validate a common-mode covariance: ``(3, 3)`` translation (m^2) or ``(6, 6)`` rigid.

    The ``(6, 6)`` form is the covariance of ``(phi, c)``: a small rotation of the target frame
    about its origin (rad) and a translation (m), rotation first.

    Raises:
        ValueError: wrong shape, not finite, not symmetric or not positive semi-definite.
    """
    if cov is None:
        return None
    c = np.asarray(cov, dtype=np.float64)
    if c.shape not in ((3, 3), (6, 6)):
        raise InvalidInputError(
            "target_common_cov: expected a (3, 3) translation covariance (m^2) or a (6, 6) "
            f"covariance of (rotation rad, translation m), got shape {c.shape}"
        )
    if not np.all(np.isfinite(c)):
        raise InvalidInputError("target_common_cov: contains NaN or inf")
    scale = float(np.max(np.abs(c)))
    if np.any(np.abs(c - c.T) > 1e-9 * scale):
        raise InvalidInputError(
            "target_common_cov: not symmetric; symmetrise it with (C + C.T) / 2"
        )
    if np.linalg.eigvalsh(c)[0] < -1e-12 * scale:
        raise InvalidInputError("target_common_cov: not positive semi-definite")
    if c.shape == (3, 3):
        full = np.zeros((6, 6))
        full[3:, 3:] = c
        return full
    return c


def add_common_mode(cov: Array, translation: Array, common: Array) -> Array:
    """Add a common-mode target-frame error to the covariance of ``(w, t)``.

    If the measured target points carry a common rigid motion ``y -> y + [phi]x y + c``, the
    estimate is ``R_hat = exp([phi]x) R``, ``t_hat = exp([phi]x) t + c``; in the error state of
    :mod:`calib.registration.result` (``R = exp([w]x) R_hat``, ``t = t_hat + dt``) that is
    ``w = -phi``, ``dt = [t]x phi - c``, so the covariance grows by ``G S G^T`` with
    ``G = [[-I, 0], [[t]x, -I]]``.

    Args:
        cov: ``(B, 6, 6)`` covariances of ``(w, t)``.
        translation: ``(B, 3)`` estimated translations (m).
        common: ``(6, 6)`` covariance of ``(phi, c)`` from :func:`as_common_cov`.
    """
    nb = cov.shape[0]
    g = np.zeros((nb, 6, 6))
    g[:, :3, :3] = -np.eye(3)
    g[:, 3:, :3] = skew(translation)
    g[:, 3:, 3:] = -np.eye(3)
    return cov + g @ common @ np.swapaxes(g, -1, -2)


def ml_batch(
    a: Array,
    b: Array,
    cov_a: Array | None,
    cov_b: Array | None,
    *,
    max_iter: int = 50,
    tol: float = 1e-12,
    common_cov: Array | None = None,
) -> dict[str, Any]:
    """Levenberg-Marquardt ML registration of ``B`` trials at once.

    Args:
        a: ``(B, N, 3)`` source points.
        b: ``(B, N, 3)`` target points.
        cov_a: ``(B, N, 3, 3)`` source covariances (m^2) or None (exact).
        cov_b: ``(B, N, 3, 3)`` target covariances (m^2) or None (exact). If both are
            None, unit isotropic covariances are used and the covariance of the result is scaled
            by the a-posteriori variance factor ``F / (3N - 6)`` (``chi2`` is then None).
        max_iter: iteration cap (every tried step counts, accepted or not).
        tol: convergence threshold on an undamped step (rad, and length relative to the
            spread).
        common_cov: ``(6, 6)`` common-mode covariance of the target frame from
            :func:`as_common_cov`, or None.

    Returns:
        dict with ``rotation (B,3,3)``, ``translation (B,3)``, ``covariance (B,6,6)``,
        ``chi2 (B,)`` or None, ``iterations (B,)``, ``converged (B,)``, ``costs (B, K)`` (``F``
        at the start and after each iteration, in the caller's units: dimensionless with
        covariances, squared length without; NaN after a trial stopped), ``rejected (B,)``
        (steps rejected because ``F`` would have grown) and ``last_step (B,)``.
    """
    if not (isinstance(max_iter, int) and max_iter >= 1):
        raise InvalidInputError(f"max_iter: expected an integer >= 1, got {max_iter!r}")
    if not tol > 0:
        raise InvalidInputError(f"tol: expected a positive step tolerance, got {tol!r}")
    nb, n, _ = a.shape
    unknown_scale = cov_a is None and cov_b is None
    if unknown_scale:
        cov_b = np.broadcast_to(np.eye(3), (nb, n, 3, 3))
    ca_ = np.zeros((nb, n, 3, 3)) if cov_a is None else cov_a
    cb_ = np.zeros((nb, n, 3, 3)) if cov_b is None else cov_b
    w = 3.0 / np.trace(ca_ + cb_, axis1=-2, axis2=-1)
    wsum = w.sum(axis=1, keepdims=True)
    ma = np.einsum("bn,bni->bi", w, a) / wsum
    mb = np.einsum("bn,bni->bi", w, b) / wsum
    ac = a - ma[:, None]
    bc = b - mb[:, None]
    s = np.sqrt(np.mean(np.sum(ac * ac, axis=-1), axis=-1))  # (B,)
    an = ac / s[:, None, None]
    bn = bc / s[:, None, None]
    s2 = (s * s)[:, None, None, None]
    san = ca_ / s2
    sbn = cb_ / s2
    r = _weighted_svd(an, bn, w)
    t = np.zeros((nb, 3))
    mag = np.sqrt(np.sum(an * an, axis=-1)) + np.sqrt(np.sum(bn * bn, axis=-1))  # (B, N)
    eye = np.eye(3)

    def linearise(r: Array, t: Array) -> tuple[Array, Array, Array, Array]:
        """Linearisation at ``(R, t)`` (normalised units).

        Returns residuals ``b - R a - t`` ``(B,N,3)``, their inverse covariances
        ``W = (S_b + R S_a R^T)^-1`` ``(B,N,3,3)``, the Jacobian ``J`` of ``R a + t`` in
        ``(w, t)`` ``(B,N,3,6)`` and ``J^T W`` ``(B,N,6,3)``.
        """
        ra = an @ np.swapaxes(r, -1, -2)  # (B,N,3)
        res = bn - ra - t[:, None]
        wi = inv(sbn + r[:, None] @ san @ np.swapaxes(r, -1, -2)[:, None])
        j = np.concatenate([skew(ra), np.broadcast_to(-eye, ra.shape + (3,))], axis=-1)
        return res, wi, j, np.swapaxes(j, -1, -2) @ wi

    r, t, lin, hist = _levenberg_marquardt(r, t, linearise, mag, max_iter, tol, max(3 * n - 6, 1))
    res, wi, j, jtw = lin
    nmat = np.sum(jtw @ j, axis=1)
    chi2 = np.einsum("bni,bnij,bnj->b", res, wi, res)
    cov_n = inv(nmat)
    t_out, cov = _to_caller_frame(r, t, cov_n, ma, mb, s)
    dof = 3 * n - 6
    chi2_out = chi2  # with given covariances, cov is already in m^2 and rad^2
    costs = hist["costs"]
    if unknown_scale:
        factor = chi2 / dof if dof > 0 else np.full(nb, np.nan)
        cov = cov * factor[:, None, None]
        chi2_out = None
        costs = costs * (s * s)[:, None]  # F in normalised units times s^2: the SSE
    if common_cov is not None:
        cov = add_common_mode(cov, t_out, common_cov)
    return {
        "rotation": r,
        "translation": t_out,
        "covariance": cov,
        "chi2": chi2_out,
        "iterations": hist["iterations"],
        "converged": hist["converged"],
        "costs": costs,
        "step_costs": hist["step_costs"] * (s * s)[:, None, None]
        if unknown_scale
        else hist["step_costs"],
        "rejected": hist["rejected"],
        "last_step": hist["last_step"],
    }


def _to_caller_frame(
    r: Array, t: Array, cov_n: Array, ma: Array, mb: Array, s: Array
) -> tuple[Array, Array]:
    """Translation and covariance from the normalised problem back to the caller's frame.

    ``t = mb + s t' - R ma``; a change ``(w, dt')`` moves it by ``dt = [R ma]x w + s dt'``, so
    the covariance is ``J C J^T`` with that ``(6, 6)`` Jacobian ``J`` (rotation first).

    Args:
        r: ``(B, 3, 3)`` rotations.
        t: ``(B, 3)`` normalised translations.
        cov_n: ``(B, 6, 6)`` their covariance (rad^2, normalised length^2).
        ma: ``(B, 3)`` the weighted centroid of the source.
        mb: ``(B, 3)`` the weighted centroid of the target.
        s: ``(B,)`` the length scale.
    """
    eye = np.eye(3)
    rma = np.einsum("bij,bj->bi", r, ma)
    t_out = mb + s[:, None] * t - rma
    jb = np.zeros((r.shape[0], 6, 6))
    jb[:, :3, :3] = eye
    jb[:, 3:, :3] = skew(rma)
    jb[:, 3:, 3:] = s[:, None, None] * eye
    return t_out, jb @ cov_n @ np.swapaxes(jb, -1, -2)


def _levenberg_marquardt(
    r: Array, t: Array, linearise: Any, mag: Array, max_iter: int, tol: float, dof: int
) -> tuple[Array, Array, tuple[Array, ...], dict[str, Array]]:
    """Minimise ``F = sum r^T W r`` from ``(r, t)``; see the module docstring for the rules.

    A step from ``x_k`` is accepted when it does not raise the cost with the weights held at
    ``x_k``, ``F_k(x) = sum r_i(x)^T W_i(x_k) r_i(x)``, by more than ``_DECREMENT_TOL F / dof``
    or by its rounding error (:func:`rounding` below). Converged: an undamped step below ``tol``,
    or a rejected step whose predicted decrease of ``F_k`` (its quadratic model) is below
    ``_DECREMENT_TOL`` times the a-posteriori variance ``F / dof``: what is left would move the
    estimate by less than 1e-6 of its standard deviation, and ``F`` changes less than its own
    rounding there (large-residual data). If the end point's ``F`` exceeds the start's by more
    than that slack (never seen; the safeguard of "never worse than the closed form"), the start
    is returned, not converged.

    Returns the final ``(R, t)``, the linearisation there and the history (``costs``,
    ``step_costs``, ``iterations``, ``converged``, ``rejected``, ``last_step``).
    """
    nb = r.shape[0]
    lin = linearise(r, t)
    cost = np.einsum("bni,bnij,bnj->b", lin[0], lin[1], lin[0])
    start = (r, t, lin, cost)
    costs = [cost.copy()]
    step_costs = []
    lam = np.zeros(nb)
    iters = np.zeros(nb, dtype=np.int64)
    rejected = np.zeros(nb, dtype=np.int64)
    last_step = np.full(nb, np.inf)
    done = np.zeros(nb, dtype=bool)
    converged = np.zeros(nb, dtype=bool)
    eye6 = np.eye(6)

    def rounding(lin: tuple[Array, ...], t: Array) -> Array:
        """A bound on the rounding error of ``F`` at ``lin`` (``(B,)``).

        ``dF = 2 sum (W r) . dr``, each residual component formed from numbers of size
        ``|b| + |a| + |t|`` to relative ``eps``.
        """
        u = np.abs(np.einsum("bnij,bnj->bni", lin[1], lin[0]))
        size = mag + np.sqrt(np.sum(t * t, axis=-1))[:, None]
        return 16.0 * _EPS * np.einsum("bni,bn->b", u, size)

    for _ in range(max_iter):
        res, wi, j, jtw = lin
        nmat = np.sum(jtw @ j, axis=1)
        g = np.sum(jtw @ res[..., None], axis=1)[..., 0]
        diag = np.diagonal(nmat, axis1=-2, axis2=-1)
        damped = nmat + lam[:, None, None] * (diag[..., None] * eye6)
        delta = -solve_stack(damped, g[..., None])[..., 0]
        active = ~done
        step = np.max(np.abs(delta), axis=-1)
        delta[~active] = 0.0
        r_new = tf.rotvec_to_matrix(delta[:, :3]) @ r
        t_new = t + delta[:, 3:]
        lin_new = linearise(r_new, t_new)
        frozen = np.einsum("bni,bnij,bnj->b", lin_new[0], wi, lin_new[0])
        cost_new = np.einsum("bni,bnij,bnj->b", lin_new[0], lin_new[1], lin_new[0])
        # Rises below 1e-12 of the variance factor are rounding (they move the estimate by
        # < 1e-6 sigma); accepting them keeps well-behaved runs on the plain Gauss-Newton path.
        slack = np.maximum(_DECREMENT_TOL * np.maximum(cost, 0.0) / dof, rounding(lin, t))
        accept = active & (frozen <= cost + slack)
        iters += active
        rejected += active & ~accept
        # An undamped step below tol: at the fixed point, whether or not the tiny step helped.
        small = active & (lam == 0.0) & (step < tol)
        pred = -2.0 * np.einsum("bi,bi->b", delta, g) - np.einsum(
            "bi,bij,bj->b", delta, nmat, delta
        )
        small |= active & ~accept & (pred <= slack)
        last_step = np.where(accept, step, last_step)
        step_costs.append(np.where(accept[:, None], np.stack([cost, frozen], axis=-1), np.nan))
        r = np.where(accept[:, None, None], r_new, r)
        t = np.where(accept[:, None], t_new, t)
        lin = _select(accept, lin_new, lin)
        cost = np.where(accept, cost_new, cost)
        lam = np.where(accept, lam / 10.0, np.maximum(lam * 10.0, _LAMBDA_START))
        lam = np.where(lam < _LAMBDA_MIN, 0.0, lam)
        converged |= small
        stalled = active & ~small & (lam > _LAMBDA_MAX)
        done |= small | stalled
        costs.append(np.where(active, cost, np.nan))
        if np.all(done):
            break
    start_slack = np.maximum(
        _DECREMENT_TOL * np.maximum(start[3], 0.0) / dof, rounding(*start[2:3], start[1])
    )
    worse = cost > start[3] + start_slack
    if np.any(worse):
        r = np.where(worse[:, None, None], start[0], r)
        t = np.where(worse[:, None], start[1], t)
        lin = _select(worse, start[2], lin)
        converged &= ~worse
        costs.append(np.where(worse, start[3], np.nan))
    history = {
        "costs": np.stack(costs, axis=1),
        "step_costs": np.stack(step_costs, axis=1),
        "iterations": iters,
        "converged": converged,
        "rejected": rejected,
        "last_step": last_step,
    }
    return r, t, lin, history


def _select(mask: Array, new: tuple[Array, ...], old: tuple[Array, ...]) -> tuple[Array, ...]:
    """Per trial, the arrays of ``new`` where ``mask`` is set, else those of ``old``."""
    return tuple(
        np.where(mask.reshape((mask.size,) + (1,) * (x.ndim - 1)), xn, x)
        for x, xn in zip(old, new, strict=True)
    )
