"""Multi-camera triangulation: DLT start and Gauss-Newton refinement, with covariance.

Cameras, their convention and distortion: :mod:`calib.camera` (re-exported here).

Triangulation (Hartley and Zisserman, *Multiple View Geometry*, 2nd ed., sec. 12.2 and 4.1):
the linear (DLT) estimate is the right singular vector of the stacked rows
``u P_3 - P_1, v P_3 - P_2`` of each camera's ``P = K [R | t]`` with the smallest singular value
(computed as the eigenvector of the 4 x 4 ``A^T A`` with the smallest eigenvalue); Gauss-Newton
then minimises
the weighted reprojection error ``sum_c |pi_c(X) - m_c|^2 / sigma_c^2`` over ``X``; the
covariance of ``X`` is the inverse Gauss-Newton normal matrix ``(J^T W J)^-1`` (first order,
exact for Gaussian pixel noise in the limit of small noise). Pixels passed to :func:`triangulate`
are undistorted (use :func:`undistort_pixels` first).

Everything is vectorised over points; each point may be seen by any subset of the cameras
(``mask``). Units: metres and pixels.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from calib.camera._pinhole import (
    PinholeCamera,
)
from calib.errors import InvalidInputError

__all__ = ["Triangulation", "triangulate"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Triangulation:
    """Triangulated points with their first-order covariance and diagnostics.

    Attributes:
        points: ``(N, 3)`` points in the reference frame, m (NaN where ``n_cameras < 2``).
        cov: ``(N, 3, 3)`` covariance ``(J^T W J)^-1``, m^2 (NaN where not triangulated).
        n_cameras: ``(N,)`` cameras used per point.
        rms_px: ``(N,)`` RMS reprojection residual, pixels.
        iterations: Gauss-Newton iterations run.
        converged: ``(N,)`` whether the last step was below the tolerance.
        valid: ``(N,)`` ``n_cameras >= 2`` and finite.
        sensitivity: ``(N, C, 3, 2)`` ``dX / dm_c = (J^T W J)^-1 J_c^T W_c``, how the point moves
            per pixel of error in camera ``c`` (zero for unused cameras); propagates any pixel
            error covariance ``S_c`` as ``sum_c G_c S_c G_c^T`` (e.g. a systematic one).
    """

    points: Array
    cov: Array
    n_cameras: NDArray[np.int64]
    rms_px: Array
    iterations: int
    converged: NDArray[np.bool_]
    valid: NDArray[np.bool_]
    sensitivity: Array


def _check_inputs(
    pixels: ArrayLike, cameras: Sequence[PinholeCamera], mask: ArrayLike | None
) -> tuple[Array, NDArray[np.bool_], bool]:
    if len(cameras) < 2:
        raise InvalidInputError(
            f"cameras: need at least 2 cameras to triangulate, got {len(cameras)}"
        )
    m = np.asarray(pixels, dtype=np.float64)
    single = m.ndim == 2
    if single:
        m = m[None]
    if m.ndim != 3 or m.shape[1:] != (len(cameras), 2):
        raise InvalidInputError(
            f"pixels: expected (C, 2) or (N, C, 2) with C = {len(cameras)} cameras, "
            f"got {np.shape(pixels)}"
        )
    if mask is None:
        mk = np.all(np.isfinite(m), axis=2)
    else:
        mk = np.asarray(mask, dtype=bool)
        if single and mk.ndim == 1:
            mk = mk[None]
        if mk.shape != m.shape[:2]:
            raise InvalidInputError(f"mask: expected shape {m.shape[:2]}, got {np.shape(mask)}")
        if np.any(~np.isfinite(m[mk])):
            raise InvalidInputError("pixels: NaN or inf in an observation marked valid by mask")
    return m, mk, single


def _project_with_jacobian(x: Array, rs: Array, ts: Array, ks: Array) -> tuple[Array, Array, Array]:
    """Projections ``(N, C, 2)``, their Jacobians wrt X ``(N, C, 2, 3)`` and depths ``(N, C)``."""
    pc = np.einsum("cij,nj->nci", rs, x) + ts[None]
    z = pc[..., 2]
    zs = np.where(np.abs(z) > 1e-12, z, 1e-12)
    xn = pc[..., 0] / zs
    yn = pc[..., 1] / zs
    fx, fy = ks[:, 0, 0], ks[:, 1, 1]
    s, cx, cy = ks[:, 0, 1], ks[:, 0, 2], ks[:, 1, 2]
    u = fx * xn + s * yn + cx
    v = fy * yn + cy
    # d(xn, yn)/d(pc): [[1/z, 0, -x/z^2], [0, 1/z, -y/z^2]]
    dn = np.zeros(pc.shape[:2] + (2, 3))
    dn[..., 0, 0] = 1.0 / zs
    dn[..., 0, 2] = -xn / zs
    dn[..., 1, 1] = 1.0 / zs
    dn[..., 1, 2] = -yn / zs
    kk = ks[:, :2, :2]
    j = (kk @ dn) @ rs  # K_2x2 d(xn, yn)/d(pc) R per point and camera (batched matmuls)
    return np.stack([u, v], axis=-1), j, z


def _normal_equations(jw: Array, j: Array, r: Array) -> tuple[Array, Array]:
    """``J^T W J`` ``(N, 3, 3)`` and ``J^T W r`` ``(N, 3)`` from ``(N, C, 2, 3)`` blocks.

    The ``C`` cameras' two rows each are stacked (``(N, 2C, 3)``), so both sums are one batched
    matmul per point.
    """
    n = j.shape[0]
    jw_t = np.swapaxes(jw.reshape(n, -1, 3), 1, 2)
    return jw_t @ j.reshape(n, -1, 3), (jw_t @ r.reshape(n, -1, 1))[..., 0]


def _dlt(mz: Array, w: Array, ps: Array, ok: NDArray[np.bool_]) -> Array:
    """The linear (DLT) start ``(N, 3)`` of the points seen by two cameras or more (else 0)."""
    n, c = w.shape
    # DLT: rows u P3 - P1 and v P3 - P2, scaled by 1/sigma; unobserved rows are zero.
    a = np.empty((n, c, 2, 4))
    a[:, :, 0] = mz[..., 0:1] * ps[None, :, 2] - ps[None, :, 0]
    a[:, :, 1] = mz[..., 1:2] * ps[None, :, 2] - ps[None, :, 1]
    a *= np.sqrt(w)[..., None, None]
    a = a.reshape(n, 2 * c, 4)
    # normalise rows for conditioning
    norms = np.linalg.norm(a, axis=2, keepdims=True)
    a = a / np.where(norms > 0, norms, 1.0)
    x = np.zeros((n, 3))
    if np.any(ok):
        # The null vector of A is the eigenvector of A^T A (4 x 4) with the smallest eigenvalue.
        # That squares A's condition number, which is harmless for a start that Gauss-Newton
        # refines, and costs a third of an SVD of the (2C x 4) rows.
        a_ok = a[ok]
        _, vecs = np.linalg.eigh(np.swapaxes(a_ok, 1, 2) @ a_ok)
        h = vecs[:, :, 0]
        x[ok] = h[:, :3] / h[:, 3:4]
    return x


def _gauss_newton(
    x: Array,
    mz: Array,
    mk: NDArray[np.bool_],
    w: Array,
    cams: tuple[Array, Array, Array],
    ok: NDArray[np.bool_],
    max_iter: int,
    tol: float,
) -> tuple[Array, int, NDArray[np.bool_]]:
    """Gauss-Newton on the weighted reprojection error from ``x``: points, iterations, converged.

    ``cams`` holds the cameras' rotations, translations and intrinsics (``T_camera_ref``, ``K``).
    """
    n = x.shape[0]
    rs, ts, ks = cams
    it = 0
    converged = np.zeros(n, dtype=bool)
    ww = np.repeat(w[..., None], 2, axis=-1)  # (N, C, 2)
    for it in range(1, max_iter + 1):  # noqa: B007
        uv, j, _ = _project_with_jacobian(x, rs, ts, ks)
        r = np.where(mk[..., None], uv - mz, 0.0)
        jw = j * ww[..., None]
        h, g = _normal_equations(jw, j, r)
        h_ok = h[ok]
        step = np.zeros((n, 3))
        step[ok] = -np.linalg.solve(h_ok, g[ok][..., None])[..., 0]
        x = x + step
        converged = np.linalg.norm(step, axis=1) < tol
        if np.all(converged[ok]):
            break
    return x, it, converged


def triangulate(
    pixels: ArrayLike,
    cameras: Sequence[PinholeCamera],
    *,
    mask: ArrayLike | None = None,
    sigma_px: ArrayLike = 1.0,
    max_iter: int = 20,
    tol: float = 1e-12,
) -> Triangulation:
    """Triangulate points seen by two or more cameras (DLT start, Gauss-Newton refinement).

    Args:
        pixels: ``(C, 2)`` or ``(N, C, 2)`` undistorted pixel observations, one row per camera.
        cameras: the ``C`` cameras, all with ``T_camera_ref`` in one reference frame.
        mask: ``(N, C)`` bool, which observations exist; default: the finite ones.
        sigma_px: centroid 1-sigma in pixels: scalar, ``(C,)`` or ``(N, C)``; sets the
            weights and scales the covariance.
        max_iter: Gauss-Newton iterations at most.
        tol: stop when every point's step is below ``tol`` metres.

    Returns:
        A :class:`Triangulation`. Points with fewer than two observations are NaN with
        ``valid`` False (never silently filled).

    Raises:
        ValueError: on bad shapes, fewer than two cameras, or non-positive ``sigma_px``.
    """
    m, mk, single = _check_inputs(pixels, cameras, mask)
    n, c = mk.shape
    sig = np.broadcast_to(np.asarray(sigma_px, dtype=np.float64), (n, c))
    if not np.all(np.isfinite(sig)) or np.any(sig <= 0):
        raise InvalidInputError("sigma_px: pixel sigmas must be finite and > 0")
    w = np.where(mk, 1.0 / sig**2, 0.0)
    rs = np.stack([cam.T_camera_ref[:3, :3] for cam in cameras])
    ts = np.stack([cam.T_camera_ref[:3, 3] for cam in cameras])
    ks = np.stack([cam.K for cam in cameras])
    ps = np.stack([cam.projection_matrix for cam in cameras])
    n_cam = mk.sum(axis=1)
    ok = n_cam >= 2
    mz = np.where(mk[..., None], m, 0.0)

    x = _dlt(mz, w, ps, ok)
    x, it, converged = _gauss_newton(x, mz, mk, w, (rs, ts, ks), ok, max_iter, tol)
    ww = np.repeat(w[..., None], 2, axis=-1)  # (N, C, 2)

    uv, j, depth = _project_with_jacobian(x, rs, ts, ks)
    r = np.where(mk[..., None], uv - mz, 0.0)
    jw = j * ww[..., None]
    h, _ = _normal_equations(jw, j, r)
    cov = np.full((n, 3, 3), np.nan)
    if np.any(ok):
        cov[ok] = np.linalg.inv(h[ok])
    # G_c = cov J_c^T W_c: (N, 1, 3, 3) @ (N, C, 3, 2)
    sens = np.where(ok[:, None, None], cov, 0.0)[:, None] @ np.swapaxes(jw, -1, -2)
    rms = np.full(n, np.nan)
    with np.errstate(invalid="ignore", divide="ignore"):
        rms[ok] = np.sqrt(np.sum(r[ok] ** 2, axis=(1, 2)) / n_cam[ok])
    valid = ok & np.all(np.isfinite(x), axis=1) & np.all(np.where(mk, depth > 0, True), axis=1)
    pts = np.where(valid[:, None], x, np.nan)
    cov = np.where(valid[:, None, None], cov, np.nan)
    out = Triangulation(
        points=pts,
        cov=cov,
        n_cameras=n_cam.astype(np.int64),
        rms_px=rms,
        iterations=it,
        converged=converged & valid,
        valid=valid,
        sensitivity=sens,
    )
    if single:
        return Triangulation(
            points=pts[0],
            cov=cov[0],
            n_cameras=out.n_cameras[:1],
            rms_px=rms[:1],
            iterations=it,
            converged=out.converged[:1],
            valid=valid[:1],
            sensitivity=sens[0],
        )
    return out
