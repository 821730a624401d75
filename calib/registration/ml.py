"""Maximum-likelihood rigid registration with anisotropic per-point covariance in both sets.

Model (errors in variables): the true source points ``x_i`` map to ``y_i = R x_i + t``; we observe
``a_i = x_i + e_i``, ``e_i ~ N(0, S_a,i)`` and ``b_i = y_i + f_i``, ``f_i ~ N(0, S_b,i)``.
Eliminating ``x_i`` exactly (the model is linear in it) leaves the profile negative
log-likelihood (Ohta & Kanatani 1998; Matei & Meer 1999)::

    F(R, t) = sum_i r_i^T W_i r_i,   r_i = b_i - R a_i - t,   W_i = (S_b,i + R S_a,i R^T)^-1

which is minimised by Gauss-Newton on SO(3) x R^3 with the update ``R <- exp([w]x) R``,
``t <- t + dt``. With ``J_i = d r_i / d(w, t) = [[R a_i]x, -I]``, each step solves
``(sum J^T W J) delta = -sum J^T W r``; ``W_i`` is re-evaluated at every iterate (its own
derivative is a second-order term in the noise and is dropped: with noise 100 times a tracker's
the fixed point was 0.4 % of a standard deviation from the exact minimiser of ``F``, and the
effect scales with the noise). The start is the SVD solution of
the points weighted by ``w_i = 3 / tr(S_b,i + S_a,i)``; the arithmetic runs on coordinates
centred at the weighted centroids and scaled to unit spread (unit independence).

At the optimum, the first-order covariance of ``(w, t)`` is ``(sum J^T W J)^-1`` and ``F`` is
chi-square distributed with ``3N - 6`` degrees of freedom when the covariances are right. With
``S_a = S_b = s^2 I`` every ``W_i`` is the same scalar and the optimum is the SVD solution.

Everything is vectorised over a leading batch axis for Monte Carlo studies.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from calib import transforms as tf
from calib.registration._vec import inv, skew, solve_stack, svd

__all__ = ["ml_batch"]

Array = NDArray[np.float64]


def _weighted_svd(a: Array, b: Array, w: Array) -> Array:
    h = np.einsum("bn,bni,bnj->bij", w, a, b)
    u, _, vt = svd(h)
    d = np.sign(np.linalg.det(u) * np.linalg.det(vt))
    d = np.where(d == 0, 1.0, d)
    v = np.swapaxes(vt, -1, -2).copy()
    v[..., :, 2] *= d[..., None]
    return v @ np.swapaxes(u, -1, -2)


def ml_batch(
    a: Array,
    b: Array,
    cov_a: Array | None,
    cov_b: Array | None,
    *,
    max_iter: int = 50,
    tol: float = 1e-12,
) -> dict[str, Any]:
    """Gauss-Newton ML registration of ``B`` trials at once.

    Args:
        a: ``(B, N, 3)`` source points.
        b: ``(B, N, 3)`` target points.
        cov_a: ``(B, N, 3, 3)`` source covariances (m^2) or None (exact).
        cov_b: ``(B, N, 3, 3)`` target covariances (m^2) or None (exact). If both are
            None, unit isotropic covariances are used and the covariance of the result is scaled
            by the a-posteriori variance factor ``F / (3N - 6)`` (``chi2`` is then None).
        max_iter: Gauss-Newton iteration cap.
        tol: convergence threshold on the step (rad, and length relative to the spread).

    Returns:
        dict with ``rotation (B,3,3)``, ``translation (B,3)``, ``covariance (B,6,6)``,
        ``chi2 (B,)`` or None, ``iterations (B,)``, ``converged (B,)``.
    """
    if not (isinstance(max_iter, int) and max_iter >= 1):
        raise ValueError(f"max_iter: expected an integer >= 1, got {max_iter!r}")
    if not tol > 0:
        raise ValueError(f"tol: expected a positive step tolerance, got {tol!r}")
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

    iters = np.zeros(nb, dtype=np.int64)
    converged = np.zeros(nb, dtype=bool)
    for _ in range(max_iter):
        res, wi, j, jtw = linearise(r, t)
        nmat = np.sum(jtw @ j, axis=1)
        g = np.sum(jtw @ res[..., None], axis=1)[..., 0]
        delta = -solve_stack(nmat, g[..., None])[..., 0]
        active = ~converged
        step = np.max(np.abs(delta), axis=-1)
        delta[~active] = 0.0
        r = tf.rotvec_to_matrix(delta[:, :3]) @ r
        t = t + delta[:, 3:]
        iters += active
        converged |= step < tol
        if np.all(converged):
            break
    # Final statistics at the solution.
    res, wi, j, jtw = linearise(r, t)
    nmat = np.sum(jtw @ j, axis=1)
    chi2 = np.einsum("bni,bnij,bnj->b", res, wi, res)
    cov_n = inv(nmat)
    # Back to the caller's frame: t = mb + s t' - R ma; dt = [R ma]x w + s dt'.
    t_out = mb + s[:, None] * t - np.einsum("bij,bj->bi", r, ma)
    jb = np.zeros((nb, 6, 6))
    jb[:, :3, :3] = eye
    jb[:, 3:, :3] = skew(np.einsum("bij,bj->bi", r, ma))
    jb[:, 3:, 3:] = s[:, None, None] * eye
    cov = jb @ cov_n @ np.swapaxes(jb, -1, -2)
    dof = 3 * n - 6
    chi2_out = chi2  # with given covariances, cov is already in m^2 and rad^2
    if unknown_scale:
        factor = chi2 / dof if dof > 0 else np.full(nb, np.nan)
        cov = cov * factor[:, None, None]
        chi2_out = None
    return {
        "rotation": r,
        "translation": t_out,
        "covariance": cov,
        "chi2": chi2_out,
        "iterations": iters,
        "converged": converged,
    }
