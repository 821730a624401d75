"""Covariance propagation for spherical instruments and frame changes, plus consistency tests.

A laser tracker measures a point in spherical coordinates of its own frame: a range ``r`` along
the beam (interferometer/ADM) and two angles (azimuth about the tracker's z axis, elevation above
its xy plane). Data sheets state the two angular errors as *transverse* lengths at the point
(e.g. "15 um + 6 um/m", ISO 10360-10 / ASME B89.4.19 maximum permissible errors), so this module
works with metric sigmas: ``sigma_r`` along the beam and ``sigma_t`` across it.

With ``u = p / |p|`` the beam direction, ``e_az = z x u / |z x u|`` (horizontal, across the beam)
and ``e_el = u x e_az`` (vertical, across the beam), independent errors give the first-order
Cartesian covariance (the Jacobian of ``(r, az, el) -> xyz`` is ``[u, r cos(el) e_az, r e_el]``)::

    C = sigma_r^2 u u^T + sigma_az^2 e_az e_az^T + sigma_el^2 e_el e_el^T

with ``sigma_az = r cos(el) sigma_azimuth_angle`` etc. when angles are given instead of lengths.

Frame changes ``p' = R p + t`` carry ``C' = R C R^T`` (exact for rigid transforms).

Units: metres and radians throughout. All functions are vectorised over a leading axis.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import stats

from calib.errors import InvalidInputError

__all__ = [
    "angular_to_cartesian_cov",
    "beam_frame",
    "chi2_consistency",
    "covariance_along_across",
    "mahalanobis_squared",
    "spherical_to_cartesian_cov",
    "transform_covariance",
]

Array = NDArray[np.float64]


def _points(points: ArrayLike, name: str = "points") -> tuple[Array, bool]:
    p = np.asarray(points, dtype=np.float64)
    single = p.ndim == 1
    p = np.atleast_2d(p)
    if p.ndim != 2 or p.shape[1] != 3:
        raise InvalidInputError(
            f"{name}: expected shape (3,) or (N, 3) in metres, got {np.shape(points)}; "
            "pass one xyz row per point"
        )
    if not np.all(np.isfinite(p)):
        raise InvalidInputError(
            f"{name}: contains NaN or inf; drop missing points before propagating"
        )
    return p, single


def _sigma(value: ArrayLike, n: int, name: str) -> Array:
    s = np.asarray(value, dtype=np.float64)
    if s.ndim == 0:
        s = np.full(n, float(s))
    if s.shape != (n,):
        raise InvalidInputError(f"{name}: expected a scalar or shape ({n},), got {np.shape(value)}")
    if not np.all(np.isfinite(s)) or np.any(s <= 0.0):
        raise InvalidInputError(
            f"{name}: standard deviations must be finite and > 0 (got min {np.min(s)!r}); "
            "a zero sigma makes the covariance singular"
        )
    return s


def beam_frame(points: ArrayLike) -> tuple[Array, Array, Array, Array]:
    """Range and orthonormal beam directions of points seen from the origin.

    Args:
        points: ``(3,)`` or ``(N, 3)`` points in the instrument frame (m), not at the origin.

    Returns:
        ``(r, u, e_az, e_el)``: range ``(N,)`` m; unit beam direction ``u``; horizontal transverse
        ``e_az = z x u`` normalised (for a beam along z, the x axis is used instead); and
        ``e_el = u x e_az``; each ``(N, 3)``. ``(u, e_az, e_el)`` is right-handed.

    Raises:
        ValueError: if a point coincides with the origin.
    """
    p, _ = _points(points)
    r = np.linalg.norm(p, axis=1)
    if np.any(r < 1e-9):
        raise InvalidInputError(
            "points: a point is at the instrument origin; the beam direction is undefined"
        )
    u = p / r[:, None]
    e_az = np.cross(np.array([0.0, 0.0, 1.0]), u)
    n = np.linalg.norm(e_az, axis=1)
    vertical = n < 1e-12
    e_az[vertical] = np.array([1.0, 0.0, 0.0]) - u[vertical] * u[vertical, :1]
    n = np.linalg.norm(e_az, axis=1)
    e_az /= n[:, None]
    e_el = np.cross(u, e_az)
    return r, u, e_az, e_el


def spherical_to_cartesian_cov(
    points: ArrayLike,
    sigma_range: ArrayLike,
    sigma_transverse: ArrayLike,
    sigma_transverse_el: ArrayLike | None = None,
) -> Array:
    """Cartesian covariance of points measured in spherical coordinates (metric sigmas).

    ``C = s_r^2 u u^T + s_az^2 e_az e_az^T + s_el^2 e_el e_el^T`` (see the module docstring).

    Args:
        points: ``(3,)`` or ``(N, 3)`` points in the instrument frame, m.
        sigma_range: 1-sigma error along the beam, m; scalar or ``(N,)``.
        sigma_transverse: 1-sigma error across the beam in the horizontal (azimuth) direction, m.
        sigma_transverse_el: the same in the vertical (elevation) direction; default equal to
            ``sigma_transverse`` (trackers state one transverse MPE).

    Returns:
        ``(3, 3)`` or ``(N, 3, 3)`` covariance in the instrument frame, m^2.

    Raises:
        ValueError: on bad shapes or non-positive sigmas.
    """
    p, single = _points(points)
    n = p.shape[0]
    s_r = _sigma(sigma_range, n, "sigma_range")
    s_az = _sigma(sigma_transverse, n, "sigma_transverse")
    s_el = (
        s_az
        if sigma_transverse_el is None
        else _sigma(sigma_transverse_el, n, "sigma_transverse_el")
    )
    _, u, e_az, e_el = beam_frame(p)
    cov = (
        s_r[:, None, None] ** 2 * np.einsum("ni,nj->nij", u, u)
        + s_az[:, None, None] ** 2 * np.einsum("ni,nj->nij", e_az, e_az)
        + s_el[:, None, None] ** 2 * np.einsum("ni,nj->nij", e_el, e_el)
    )
    return cov[0] if single else cov


def angular_to_cartesian_cov(
    points: ArrayLike,
    sigma_range: ArrayLike,
    sigma_azimuth_rad: ArrayLike,
    sigma_elevation_rad: ArrayLike,
) -> Array:
    """Cartesian covariance from range (m) and angle (rad) sigmas.

    The azimuth moves the point by ``r cos(el)`` per radian, the elevation by ``r``; this is
    :func:`spherical_to_cartesian_cov` with ``s_az = r cos(el) sigma_az``, ``s_el = r sigma_el``.

    Args:
        points: ``(3,)`` or ``(N, 3)`` points in the instrument frame, m.
        sigma_range: range sigma, m.
        sigma_azimuth_rad: azimuth sigma, rad.
        sigma_elevation_rad: elevation sigma, rad.

    Returns:
        ``(3, 3)`` or ``(N, 3, 3)`` covariance, m^2.
    """
    p, single = _points(points)
    n = p.shape[0]
    r = np.linalg.norm(p, axis=1)
    cos_el = np.hypot(p[:, 0], p[:, 1]) / np.maximum(r, 1e-300)
    s_az = _sigma(sigma_azimuth_rad, n, "sigma_azimuth_rad") * r * np.maximum(cos_el, 1e-12)
    s_el = _sigma(sigma_elevation_rad, n, "sigma_elevation_rad") * r
    cov = spherical_to_cartesian_cov(p, sigma_range, s_az, s_el)
    return cov[0] if single else cov


def transform_covariance(cov: ArrayLike, transform: ArrayLike) -> Array:
    """Covariance of ``T @ p`` for a rigid transform: ``R C R^T``.

    Args:
        cov: ``(3, 3)`` or ``(N, 3, 3)`` covariance in the source frame, m^2.
        transform: ``(4, 4)`` (or ``(3, 3)`` rotation) taking source-frame points to the target.

    Returns:
        Covariance in the target frame, same shape as ``cov``.
    """
    c = np.asarray(cov, dtype=np.float64)
    t = np.asarray(transform, dtype=np.float64)
    if c.shape[-2:] != (3, 3):
        raise InvalidInputError(f"cov: expected (3, 3) or (N, 3, 3), got {c.shape}")
    if t.shape not in ((4, 4), (3, 3)):
        raise InvalidInputError(
            f"transform: expected a (4, 4) transform or (3, 3) rotation, got {t.shape}"
        )
    r = t[:3, :3]
    return np.einsum("ij,...jk,lk->...il", r, c, r)


def covariance_along_across(cov: ArrayLike, direction: ArrayLike) -> tuple[Array, Array]:
    """1-sigma errors along a direction and the RMS of the two across it.

    Args:
        cov: ``(3, 3)`` or ``(N, 3, 3)`` covariance, m^2.
        direction: ``(3,)`` or ``(N, 3)`` line of sight (any length, not zero).

    Returns:
        ``(sigma_along, sigma_across)`` in m: ``sqrt(u^T C u)`` and
        ``sqrt((trace C - u^T C u) / 2)`` (the RMS sigma of the two transverse directions).
    """
    c = np.asarray(cov, dtype=np.float64)
    d = np.asarray(direction, dtype=np.float64)
    norm = np.linalg.norm(d, axis=-1, keepdims=True)
    if np.any(norm == 0.0):
        raise InvalidInputError(
            "direction: zero vector; give the line of sight from sensor to point"
        )
    u = d / norm
    along = np.einsum("...i,...ij,...j->...", u, c, u)
    across = (np.trace(c, axis1=-2, axis2=-1) - along) / 2.0
    return np.sqrt(np.maximum(along, 0.0)), np.sqrt(np.maximum(across, 0.0))


def mahalanobis_squared(residuals: ArrayLike, cov: ArrayLike) -> Array:
    """Squared Mahalanobis distances ``e^T C^-1 e`` of ``(..., 3)`` residuals.

    ``cov`` broadcasts against ``residuals`` (one ``(3, 3)`` for all, or one per residual).
    """
    e = np.asarray(residuals, dtype=np.float64)
    c = np.asarray(cov, dtype=np.float64)
    c_b = np.broadcast_to(c, e.shape[:-1] + (3, 3))
    sol = np.linalg.solve(c_b, e[..., None])[..., 0]
    return np.einsum("...i,...i->...", e, sol)


def chi2_consistency(
    residuals: ArrayLike, cov: ArrayLike, *, alpha: float = 1e-3
) -> tuple[float, float, bool]:
    """Test that residuals are draws of ``N(0, cov)``: Kolmogorov-Smirnov on chi^2(3).

    The squared Mahalanobis distances of zero-mean Gaussian residuals follow a chi-square
    distribution with 3 degrees of freedom; this compares their empirical distribution with it
    (``scipy.stats.kstest``) and their mean with its expectation 3.

    Args:
        residuals: ``(M, 3)`` residuals (estimate minus truth), m.
        cov: ``(3, 3)`` or ``(M, 3, 3)`` covariance claimed for them, m^2.
        alpha: significance level of the test.

    Returns:
        ``(mean_d2, p_value, passed)``: mean squared distance (3 expected), KS p-value and
        ``p_value > alpha``.
    """
    d2 = mahalanobis_squared(residuals, cov).ravel()
    p = float(stats.kstest(d2, stats.chi2(df=3).cdf).pvalue)
    return float(np.mean(d2)), p, p > alpha
