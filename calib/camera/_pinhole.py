"""Pinhole cameras with Brown-Conrady distortion: projection, and undistortion of pixels.

Camera convention (OpenCV): the camera frame has x right, y down and z forward (the optical
axis); ``T_camera_ref`` maps points of the reference frame (the rig frame, ``camera_rig``) into
the camera frame. Pixel coordinates ``(u, v)`` have the *centre* of the top-left pixel at
``(0, 0)``; ``K = [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]``. A point ``p_c = (x, y, z)`` projects
to ``(u, v) = (fx x' + cx, fy y' + cy)`` with ``(x', y') = D(x / z, y / z)``, ``D`` the
Brown-Conrady distortion (Brown 1966; Conrady 1919; OpenCV's ``k1, k2, p1, p2, k3`` order)::

    r^2 = x^2 + y^2
    x' = x (1 + k1 r^2 + k2 r^4 + k3 r^6) + 2 p1 x y + p2 (r^2 + 2 x^2)
    y' = y (1 + k1 r^2 + k2 r^4 + k3 r^6) + p1 (r^2 + 2 y^2) + 2 p2 x y

Units: metres and pixels. All names are public in :mod:`calib.camera`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from calib.errors import InvalidInputError

__all__ = ["PinholeCamera", "distort_normalized", "undistort_normalized", "undistort_pixels"]

Array = NDArray[np.float64]


def distort_normalized(xy: ArrayLike, coeffs: ArrayLike) -> Array:
    """Apply Brown-Conrady distortion ``(k1, k2, p1, p2, k3)`` to normalised coordinates.

    Args:
        xy: ``(..., 2)`` ideal normalised image coordinates ``(x / z, y / z)``.
        coeffs: ``(5,)`` distortion coefficients in OpenCV's order.

    Returns:
        ``(..., 2)`` distorted normalised coordinates.
    """
    p = np.asarray(xy, dtype=np.float64)
    k1, k2, p1, p2, k3 = np.asarray(coeffs, dtype=np.float64)
    x, y = p[..., 0], p[..., 1]
    r2 = x * x + y * y
    radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
    xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x)
    yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y
    return np.stack([xd, yd], axis=-1)


def undistort_normalized(
    xy_distorted: ArrayLike, coeffs: ArrayLike, *, iterations: int = 20, tol: float = 1e-14
) -> Array:
    """Invert :func:`distort_normalized` by fixed-point iteration (as OpenCV's undistortPoints).

    ``x <- (x_d - tangential(x)) / radial(x)``, starting at ``x = x_d``; converges for the
    moderate distortion of machine-vision lenses. Stops when the update is below ``tol``.
    """
    xd = np.asarray(xy_distorted, dtype=np.float64)
    c = np.asarray(coeffs, dtype=np.float64)
    if not np.any(c):
        return xd.copy()
    k1, k2, p1, p2, k3 = c
    x = xd.copy()
    for _ in range(iterations):
        u, v = x[..., 0], x[..., 1]
        r2 = u * u + v * v
        radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
        dx = 2.0 * p1 * u * v + p2 * (r2 + 2.0 * u * u)
        dy = p1 * (r2 + 2.0 * v * v) + 2.0 * p2 * u * v
        new = np.stack([(xd[..., 0] - dx) / radial, (xd[..., 1] - dy) / radial], axis=-1)
        step = np.max(np.abs(new - x)) if new.size else 0.0
        x = new
        if step < tol:
            break
    return x


@dataclass(frozen=True)
class PinholeCamera:
    """A calibrated pinhole camera (OpenCV convention, see the module docstring).

    Attributes:
        K: ``(3, 3)`` intrinsics, pixels.
        T_camera_ref: ``(4, 4)`` maps reference-frame points (m) into the camera frame.
        width: image width, pixels.
        height: image height, pixels.
        distortion: ``(5,)`` Brown-Conrady ``(k1, k2, p1, p2, k3)``; zeros for none.
        name: label, e.g. ``"camera_0"``.
    """

    K: Array
    T_camera_ref: Array
    width: int
    height: int
    distortion: Array = field(default_factory=lambda: np.zeros(5))
    name: str = "camera"

    def __post_init__(self) -> None:
        k = np.asarray(self.K, dtype=np.float64)
        t = np.asarray(self.T_camera_ref, dtype=np.float64)
        d = np.asarray(self.distortion, dtype=np.float64)
        if k.shape != (3, 3) or k[0, 0] <= 0 or k[1, 1] <= 0 or k[2, 2] != 1.0:
            raise InvalidInputError(
                f"PinholeCamera.K: expected [[fx,0,cx],[0,fy,cy],[0,0,1]] with fx, fy > 0, "
                f"got {k.tolist()}"
            )
        if t.shape != (4, 4):
            raise InvalidInputError(f"PinholeCamera.T_camera_ref: expected (4, 4), got {t.shape}")
        r = t[:3, :3]
        if not np.allclose(r @ r.T, np.eye(3), atol=1e-9) or np.linalg.det(r) < 0:
            raise InvalidInputError(
                "PinholeCamera.T_camera_ref: rotation part is not a proper rotation"
            )
        if d.shape != (5,):
            raise InvalidInputError(
                f"PinholeCamera.distortion: expected (5,) k1,k2,p1,p2,k3, got {d.shape}"
            )
        if int(self.width) <= 0 or int(self.height) <= 0:
            raise InvalidInputError(
                f"PinholeCamera.width/height: must be positive pixels, got "
                f"{self.width} x {self.height}"
            )
        object.__setattr__(self, "K", k)
        object.__setattr__(self, "T_camera_ref", t)
        object.__setattr__(self, "distortion", d)

    @property
    def T_ref_camera(self) -> Array:
        """``(4, 4)`` pose of the camera in the reference frame (inverse of ``T_camera_ref``)."""
        r, t = self.T_camera_ref[:3, :3], self.T_camera_ref[:3, 3]
        out = np.eye(4)
        out[:3, :3] = r.T
        out[:3, 3] = -r.T @ t
        return out

    @property
    def center(self) -> Array:
        """``(3,)`` projection centre in the reference frame, m."""
        return self.T_ref_camera[:3, 3]

    @property
    def projection_matrix(self) -> Array:
        """``(3, 4)`` ``P = K [R | t]`` (ideal, without distortion)."""
        return self.K @ self.T_camera_ref[:3, :]

    def to_camera(self, points: ArrayLike) -> Array:
        """Reference-frame points ``(..., 3)`` in the camera frame, m."""
        p = np.asarray(points, dtype=np.float64)
        return p @ self.T_camera_ref[:3, :3].T + self.T_camera_ref[:3, 3]

    def project(self, points: ArrayLike, *, distort: bool = True) -> Array:
        """Pixel coordinates ``(..., 2)`` of reference-frame points (with distortion if any).

        Points behind the camera (z <= 0) give NaN pixels; check :meth:`to_camera` first.
        """
        pc = self.to_camera(points)
        z = pc[..., 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            xy = pc[..., :2] / np.where(z > 0, z, np.nan)[..., None]
        if distort and np.any(self.distortion):
            xy = distort_normalized(xy, self.distortion)
        return xy @ self.K[:2, :2].T + self.K[:2, 2]

    def in_image(self, pixels: ArrayLike, margin_px: float = 0.0) -> NDArray[np.bool_]:
        """Whether pixels lie inside the sensor (pixel centres 0..width-1), ``margin_px`` in."""
        uv = np.asarray(pixels, dtype=np.float64)
        lo = -0.5 + margin_px
        return (
            (uv[..., 0] >= lo)
            & (uv[..., 0] <= self.width - 0.5 - margin_px)
            & (uv[..., 1] >= lo)
            & (uv[..., 1] <= self.height - 0.5 - margin_px)
        )


def undistort_pixels(pixels: ArrayLike, camera: PinholeCamera) -> Array:
    """Distorted pixels ``(..., 2)`` of ``camera`` to ideal (undistorted) pixels."""
    uv = np.asarray(pixels, dtype=np.float64)
    if not np.any(camera.distortion):
        return uv.copy()
    k = camera.K
    xy = np.stack(
        [
            (uv[..., 0] - k[0, 2] - k[0, 1] * (uv[..., 1] - k[1, 2]) / k[1, 1]) / k[0, 0],
            (uv[..., 1] - k[1, 2]) / k[1, 1],
        ],
        axis=-1,
    )
    xy = undistort_normalized(xy, camera.distortion)
    return xy @ k[:2, :2].T + k[:2, 2]
