"""The camera rig's measuring driver: image a target, add noise, triangulate, attach covariance.

For one fixture target at ``N`` poses: which cameras see it (``_visibility.py``),
where each camera images its centroid (true projection, plus the non-rigid errors of
``_error_model.py`` when the rig has them), ``repeats`` noisy images per point undistorted
with the rig's calibrated lenses and triangulated with its calibrated cameras
(:func:`calib.triangulation.triangulate`), the mean, and its covariance: the random part from
the Gauss-Newton Jacobian over ``repeats`` plus the systematic part (calibration error and
non-rigid errors, which do not average). Everything is in the rig frame.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from calib import transforms as tf
from calib.camera import Triangulation, triangulate, undistort_pixels
from sim.camera._error_model import nonrigid_covariance
from sim.camera._visibility import camera_visibility
from sim.measurement import Measurement

if TYPE_CHECKING:
    from sim.camera._rig import CameraRig
    from sim.robot import SimRobot


__all__ = ["exact_points", "measure_target", "true_pixels"]

Array = NDArray[np.float64]


def true_pixels(rig: CameraRig, pr: Array, normals_w: Array, mask: NDArray[np.bool_]) -> Array:
    """``(N, C, 2)`` the centroids each camera images (before noise), px.

    The true projection of the targets at ``pr`` (rig frame); with the rig's non-rigid errors
    (``rig.nonrigid``) the incidence-dependent centroid bias and the residual distortion field
    are added.
    """
    n, c_n = pr.shape[0], len(rig.cameras)
    pix = np.zeros((n, c_n, 2))
    nrm = normals_w @ rig.T_world_rig[:3, :3]  # rig frame: R_rig_world n
    for c, cam in enumerate(rig.cameras):
        ok = mask[:, c]
        if rig.nonrigid is None:
            pix[ok, c] = cam.project(pr[ok])
            continue
        seen = rig.nonrigid.biased_points(c, pr[ok], nrm[ok], cam.center)
        p = cam.project(seen)
        pix[ok, c] = p + rig.nonrigid.pixel_offsets(c, p, cam.width, cam.height)
    return pix


def _undistorted(rig: CameraRig, pixels: Array) -> Array:
    """``(..., C, 2)`` pixels undistorted with each camera's calibrated lens (``pixels`` alike)."""
    out = np.empty_like(pixels)
    for c, cam in enumerate(rig.calibrated_cameras):
        out[..., c, :] = undistort_pixels(pixels[..., c, :], cam)
    return out


def _missing_reasons(
    rig: CameraRig, valid: NDArray[np.bool_], n_cam: NDArray[np.int64], why: NDArray[np.str_]
) -> NDArray[np.str_]:
    """Why each invalid point is missing: too few cameras (with each camera's reason)."""
    need = rig.config.min_cameras
    reasons = np.full(valid.shape[0], "", dtype=object)
    for i in np.flatnonzero(~valid):
        if n_cam[i] >= need:
            reasons[i] = f"triangulation failed with {n_cam[i]} cameras"
            continue
        details = "; ".join(
            f"{rig.camera_names[c].removeprefix(rig.name + '_')} {why[i, c]}"
            for c in range(why.shape[1])
            if why[i, c]
        )
        plural = "s" if n_cam[i] != 1 else ""
        reasons[i] = f"seen by {n_cam[i]} camera{plural} (needs {need}): {details}"
    return reasons.astype(str)


def _covariances(
    rig: CameraRig,
    tri: Triangulation,
    mean: Array,
    nrm_rig: Array,
    mask: NDArray,
    valid: NDArray,
    reps: int,
) -> tuple[Array, Array]:
    """``(cov_random, cov_systematic)`` ``(N, 3, 3)`` of the mean points (NaN where invalid)."""
    n, c_n = mean.shape[0], len(rig.cameras)
    cov_r = np.full((n, 3, 3), np.nan)
    cov_s = np.full((n, 3, 3), np.nan)
    if np.any(valid):
        covs = tri.cov.reshape(n, reps, 3, 3)[valid]
        cov_r[valid] = covs.mean(axis=1) / reps
        sens = tri.sensitivity.reshape(n, reps, c_n, 3, 2)[valid, 0]
        cov_s[valid] = rig.systematic_covariance(mean[valid], sens, mask[valid])
        if rig.nonrigid is not None:
            cov_s[valid] += nonrigid_covariance(
                rig.nonrigid, rig.calibrated_cameras, mean[valid], nrm_rig[valid], sens, mask[valid]
            )
    return cov_r, cov_s


def measure_target(
    rig: CameraRig,
    robot: SimRobot,
    q: Array,
    target: str,
    positions_w: Array,
    normals_w: Array,
    rng: np.random.Generator | None,
    *,
    repeats: int,
    return_raw: bool,
    noise: bool,
) -> Measurement:
    """Image and triangulate one target at every pose (:meth:`sim.camera.CameraRig.measure`).

    Args:
        rig: the :class:`sim.camera.CameraRig`.
        robot: the :class:`sim.robot.SimRobot` (ray casts).
        q: ``(N, 6)`` commanded joint angles, rad (checked by the caller).
        target: the fixture target.
        positions_w: ``(N, 3)`` its true world positions, m.
        normals_w: ``(N, 3)`` its true world normals.
        rng: generator of the centroid noise (``(N, repeats, C, 2)`` normals; unused without
            ``noise``).
        repeats: images per point.
        return_raw: keep the ``(N, repeats, 3)`` triangulated repeats.
        noise: False: exact centroids (the systematic errors still apply).

    Returns:
        The :class:`sim.measurement.Measurement` in the rig frame.
    """
    cfg = rig.config
    n, c_n = q.shape[0], len(rig.cameras)
    mask, why, pos_w = camera_visibility(rig, robot, q, target, positions_w, normals_w)
    pr = tf.apply(rig.T_rig_world, pos_w)
    pix = true_pixels(rig, pr, normals_w, mask)
    if noise:
        e = rng.standard_normal((n, repeats, c_n, 2)) * cfg.centroid_sigma_px
    else:
        e = np.zeros((n, repeats, c_n, 2))
    und = _undistorted(rig, pix[:, None] + e)
    n_cam = mask.sum(axis=1)
    valid = n_cam >= cfg.min_cameras
    tri = triangulate(
        und.reshape(n * repeats, c_n, 2),
        rig.calibrated_cameras,
        mask=np.repeat(mask & valid[:, None], repeats, axis=0),
        sigma_px=cfg.centroid_sigma_px,
    )
    raw = tri.points.reshape(n, repeats, 3)
    valid &= np.all(tri.valid.reshape(n, repeats), axis=1)
    mean = np.where(valid[:, None], raw.mean(axis=1), np.nan)
    nrm_rig = normals_w @ rig.T_world_rig[:3, :3]
    cov_r, cov_s = _covariances(rig, tri, mean, nrm_rig, mask, valid, repeats)
    raw[~valid] = np.nan
    return Measurement(
        points=mean,
        cov=cov_r + cov_s,
        valid=valid,
        reasons=_missing_reasons(rig, valid, n_cam, why),
        frame=rig.frame,
        sensor=rig.name,
        n_repeats=int(repeats),
        raw=raw if return_raw else None,
        cov_random=cov_r,
        cov_systematic=cov_s,
        n_sources=n_cam.astype(np.int64),
        source_mask=mask,
        source_names=rig.camera_names,
        target=target,
        source_reasons=why,
    )


def exact_points(
    rig: CameraRig, positions_w: Array, normals_w: Array, mask: NDArray[np.bool_]
) -> tuple[Array, NDArray[np.bool_]]:
    """Noise-free triangulated points of targets seen by the cameras in ``mask``.

    What :func:`measure_target` returns without noise and with one repeat (the rig's
    calibration and non-rigid errors still apply), for a visibility ``mask`` already known:
    no ray casts and no covariances, so a rig of the same layout with other error draws can
    re-image the same poses in about a millisecond (``_common_mode.py``).

    Args:
        rig: the :class:`sim.camera.CameraRig`.
        positions_w: ``(N, 3)`` the targets' true world positions, m.
        normals_w: ``(N, 3)`` their true world normals.
        mask: ``(N, C)`` which cameras see each target.

    Returns:
        ``(points (N, 3) rig frame m, NaN where invalid; valid (N,))``.
    """
    n_cam = mask.sum(axis=1)
    valid = n_cam >= rig.config.min_cameras
    pix = true_pixels(rig, tf.apply(rig.T_rig_world, positions_w), normals_w, mask)
    und = _undistorted(rig, pix)
    tri = triangulate(
        und,
        rig.calibrated_cameras,
        mask=mask & valid[:, None],
        sigma_px=rig.config.centroid_sigma_px,
    )
    valid = valid & np.asarray(tri.valid, dtype=bool)
    return np.where(valid[:, None], tri.points, np.nan), valid
