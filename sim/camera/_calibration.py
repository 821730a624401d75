"""The camera rig's own calibration error: its one-off draw and its first-order covariance.

A rig believes its cameras to be where its calibration put them. :func:`draw_calibration`
draws, once per rig, how far that belief is off (focal length, principal point, camera pose,
residual ``k1``, the scale of the whole rig) with the 1-sigma sizes of
:class:`sim.camera.RigCalibrationErrorModel`, and returns the *calibrated* cameras the rig
triangulates with; :func:`calibration_covariance` propagates the same sizes to the triangulated
points. Both work in the rig frame.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from calib import transforms as tf
from calib.camera import PinholeCamera
from sim.camera._config import RigCalibrationErrorModel

__all__ = ["calibration_covariance", "draw_calibration", "scaled_cameras"]

Array = NDArray[np.float64]


def draw_calibration(
    cameras: Sequence[PinholeCamera], error: RigCalibrationErrorModel, rng: np.random.Generator
) -> tuple[Array, float, list[PinholeCamera]]:
    """Draw the rig's calibration error and the cameras as the rig believes them.

    Args:
        cameras: the true cameras (rig frame).
        error: 1-sigma sizes.
        rng: generator, consumed as ``(C, 10)`` standard normals then one for the scale.

    Returns:
        ``(deltas (C, 10), scale_error, calibrated_cameras)``; ``deltas`` per camera are
        ``(df px, dcx px, dcy px, rotation (3) rad, position (3) m, dk1)``, applied as
        ``T_camera_ref' = T(rotvec, position) T_camera_ref`` with the translation then scaled
        by ``1 + scale_error``.
    """
    z = rng.standard_normal((len(cameras), 10))
    stds = np.array(
        [error.focal_std_px, error.principal_point_std_px, error.principal_point_std_px]
        + [error.rotation_std_rad] * 3
        + [error.position_std_m] * 3
        + [error.k1_residual_std]
    )
    deltas = z * stds
    scale_error = float(rng.standard_normal() * error.scale_std)
    calibrated: list[PinholeCamera] = []
    for cam, d in zip(cameras, deltas, strict=True):
        k = cam.K.copy()
        k[0, 0] += d[0]
        k[1, 1] += d[0]
        k[0, 2] += d[1]
        k[1, 2] += d[2]
        left = tf.homogeneous(tf.rotvec_to_matrix(d[3:6]), d[6:9])
        t = left @ cam.T_camera_ref
        t[:3, 3] *= 1.0 + scale_error
        dist = cam.distortion.copy()
        dist[0] += d[9]
        calibrated.append(PinholeCamera(k, t, cam.width, cam.height, dist, cam.name))
    return deltas, scale_error, calibrated


def scaled_cameras(cameras: Sequence[PinholeCamera], scale: float) -> list[PinholeCamera]:
    """The cameras with their translations scaled by ``1 + scale`` (a wrong scale bar)."""
    out = []
    for cam in cameras:
        t = cam.T_camera_ref.copy()
        t[:3, 3] *= 1.0 + scale
        out.append(dataclasses.replace(cam, T_camera_ref=t))
    return out


def calibration_covariance(
    cameras: Sequence[PinholeCamera],
    error: RigCalibrationErrorModel,
    points_rig: Array,
    sensitivity: Array,
    mask: NDArray[np.bool_],
) -> Array:
    """First-order covariance of the calibration error at triangulated points, m^2.

    With ``G_c`` the triangulation's sensitivity to pixels of camera ``c`` and ``S_c`` the
    pixel covariance the calibration uncertainty induces there::

        S_c = s_f^2 n n^T + s_pp^2 I + s_rot^2 J [p]x [p]x^T J^T + s_pos^2 J J^T
              + s_k1^2 f^2 r^4 n n^T
        C_sys = sum_c G_c S_c G_c^T + s_scale^2 X X^T

    where ``p`` is the point in camera coordinates, ``n = (x/z, y/z)``, ``r = |n|``,
    ``J = f / z [[1, 0, -x/z], [0, 1, -y/z]]`` and ``X`` the point in the rig frame (a scale
    error is a similarity about the rig origin).

    Args:
        cameras: the calibrated cameras (rig frame).
        error: 1-sigma sizes.
        points_rig: ``(N, 3)`` triangulated points, m.
        sensitivity: ``(N, C, 3, 2)`` triangulation sensitivity to each camera's pixels, m/px.
        mask: ``(N, C)`` cameras used per point.

    Returns:
        ``(N, 3, 3)`` covariance, m^2.
    """
    n = points_rig.shape[0]
    out = np.zeros((n, 3, 3))
    if error.is_zero:
        return out
    for c, cam in enumerate(cameras):
        pc = cam.to_camera(points_rig)
        z = pc[:, 2]
        xn, yn = pc[:, 0] / z, pc[:, 1] / z
        f = cam.K[0, 0]
        nn = np.stack([xn, yn], axis=1)
        j = np.zeros((n, 2, 3))
        j[:, 0, 0] = f / z
        j[:, 0, 2] = -f * xn / z
        j[:, 1, 1] = f / z
        j[:, 1, 2] = -f * yn / z
        jp = j @ tf.skew(pc)
        r4 = (xn**2 + yn**2) ** 2
        s = (
            (error.focal_std_px**2 + error.k1_residual_std**2 * f**2 * r4)[:, None, None]
            * np.einsum("ni,nj->nij", nn, nn)
            + error.principal_point_std_px**2 * np.eye(2)
            + error.rotation_std_rad**2 * jp @ np.swapaxes(jp, 1, 2)
            + error.position_std_m**2 * j @ np.swapaxes(j, 1, 2)
        )
        g = sensitivity[:, c]
        contrib = g @ s @ np.swapaxes(g, 1, 2)
        out += np.where(mask[:, c, None, None], contrib, 0.0)
    out += error.scale_std**2 * np.einsum("ni,nj->nij", points_rig, points_rig)
    return out
