"""Non-rigid systematic errors of the virtual camera rig (option, off by default).

The calibration error of :class:`sim.camera.RigCalibrationErrorModel` (focal length, principal
point, camera pose drawn independently per camera) moves the whole reconstruction almost
rigidly, and any registration absorbs that. What survives a registration, and makes a
motion-capture class system such as the paper's TENYOUN 3DMoCap-GC130 land at 0.39 mm residual
RMS against the tracker's 0.074 mm (Liu et al. 2016, Table 2), is the part that is not rigid.
:class:`CameraErrorModel` adds three such sources, each drawn once per rig:

* **Residual lens distortion** per camera: after calibration a smooth displacement field is
  left across each image (the misfit of the low-order radial/tangential model). It is a 2-D
  cosine series over the image, ``d(u, v) = sum_{m, n <= K} c_mn cos(pi m s) cos(pi n t)``
  with ``s = u / (W - 1)``, ``t = v / (H - 1)``, per image axis, without the constant term (a
  principal-point error); coefficients ``N(0, sigma_c^2)`` sized so that the field's RMS over
  the image is ``distortion_residual_px`` per axis. A point's expected pixel covariance is
  ``sigma_c^2 sum_mn phi_mn(u, v)^2 I``.
* **Scale** of the rig (its scale bar or wand length): the reconstruction is scaled by
  ``1 + s`` about the rig origin, ``s ~ N(0, scale_std^2)``; covariance ``scale_std^2 X X^T``.
* **Target-centroid bias that depends on the incidence angle**: a flat retro-reflective
  target seen at incidence ``theta`` images with its centroid displaced in the target plane
  towards the camera by ``beta_c sin(theta)`` (object space, m), ``beta_c ~ N(0,
  incidence_bias_m^2)`` per camera (threshold, ring light and layer thickness differ).

The reported covariance of each point (``Measurement.cov_systematic``) adds these to the rig's
calibration part; they are common-mode: they do not average with repeats, and the errors of
nearby points are strongly correlated (one field, one scale, one bias per camera).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from sim.errors import SimInputError

if TYPE_CHECKING:
    from calib.camera import PinholeCamera


__all__ = ["CameraErrorModel", "RigErrorState", "incidence_geometry"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class CameraErrorModel:
    """Sizes (1 sigma) of the rig's non-rigid systematic errors (module docstring).

    Attributes:
        distortion_residual_px: RMS over the image of each camera's residual distortion field,
            per image axis, px. Default 1.2 px (0.7 mrad; about 0.33 px of a 1280-pixel-wide
            sensor over the same field of view, as a 1.3-megapixel motion-capture camera such
            as the paper's GC130 class appears to be): sized, with the two terms below, so that
            with the first four-camera layout (``paper_2016_v1``, two cameras on the target)
            the 80-point cube's registration residual RMS is 4.8 to 11.6 times the tracker's on
            seeds 0-9 of ``tests/sim/cube_cell`` (median 9.2; the paper's Table 2: 0.39 vs
            0.074 mm, ratio 5, its text "about 10 times"). Unchanged for the default layout
            (four cameras on the target): in the default cell the ratio is 2.3 to 11.3 on seeds
            0-9 (median 6.2; this field is nearly all of the camera's own error there; seed
            6 is low because its robot errs 0.29 mm over the cube, twice the others, and both
            sensors carry that). The twelve-camera ``surround`` layout averages more cameras:
            2.2 to 7.4 (median 5.5).
        distortion_residual_order: highest order ``K`` of the cosine series per image axis
            (6: the field changes over about a sixth of the image, 400 px, which a 3-term
            radial model fitted over the whole image cannot follow).
        scale_std: relative scale error of the rig (scale bar / wand length), 2e-4 = 200 ppm
            (0.1 mm on a 500 mm wand; assumed for a motion-capture class calibration).
        incidence_bias_m: 1-sigma coefficient of the centroid bias ``beta sin(theta)`` per
            camera, m (50 um = 1 % of a 5 mm target at grazing incidence; assumed).
    """

    distortion_residual_px: float = 1.2
    distortion_residual_order: int = 6
    scale_std: float = 2e-4
    incidence_bias_m: float = 50e-6

    def __post_init__(self) -> None:
        for name in ("distortion_residual_px", "scale_std", "incidence_bias_m"):
            v = float(getattr(self, name))
            if not np.isfinite(v) or v < 0.0:
                raise SimInputError(f"CameraErrorModel.{name} must be finite and >= 0, got {v!r}")
        k = self.distortion_residual_order
        if not isinstance(k, int | np.integer) or not 1 <= k <= 20:
            raise SimInputError(
                f"CameraErrorModel.distortion_residual_order must be an integer 1..20, got {k!r}"
            )

    def coefficient_std(self) -> float:
        """1-sigma of each cosine coefficient, px (field RMS ``distortion_residual_px``)."""
        k = self.distortion_residual_order
        w = np.where(np.arange(k + 1) == 0, 1.0, 0.5)
        total = np.sum(np.outer(w, w)) - 1.0  # mean of phi_mn^2 over the image, (0, 0) left out
        return float(self.distortion_residual_px / np.sqrt(total))


def _modes(pix: Array, width: int, height: int, order: int) -> Array:
    """``(N, K+1, K+1)`` cosine modes ``phi_mn`` at pixels ``(N, 2)``."""
    s = pix[:, 0] / (width - 1.0)
    t = pix[:, 1] / (height - 1.0)
    m = np.arange(order + 1)
    cs = np.cos(np.pi * s[:, None] * m[None])
    ct = np.cos(np.pi * t[:, None] * m[None])
    return cs[:, :, None] * ct[:, None, :]


def incidence_geometry(
    points_rig: Array, normals_rig: Array, centre_rig: Array
) -> tuple[Array, Array]:
    """``(sin theta (N,), e (N, 3))``: incidence and the in-plane unit vector to the camera."""
    v = centre_rig[None] - points_rig
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    cos_t = np.einsum("ni,ni->n", v, normals_rig)
    e = v - cos_t[:, None] * normals_rig
    sin_t = np.linalg.norm(e, axis=1)
    e = np.where(sin_t[:, None] > 1e-12, e / np.maximum(sin_t, 1e-12)[:, None], 0.0)
    return sin_t, e


class RigErrorState:
    """One rig's drawn non-rigid errors (simulator truth; the user knows only the sizes).

    Args:
        spec: the sizes.
        n_cameras: number of cameras.
        rng: generator of the draw (consumed in a fixed order: fields, scale, biases).

    Attributes:
        coefficients: ``(C, 2, K+1, K+1)`` cosine coefficients per camera and image axis, px.
        scale: relative scale error of the reconstruction.
        bias_m: ``(C,)`` incidence-bias coefficient per camera, m.
    """

    def __init__(self, spec: CameraErrorModel, n_cameras: int, rng: np.random.Generator):
        self.spec = spec
        k = spec.distortion_residual_order
        c = rng.standard_normal((n_cameras, 2, k + 1, k + 1)) * spec.coefficient_std()
        c[:, :, 0, 0] = 0.0
        self.coefficients = c
        self.scale = float(rng.standard_normal() * spec.scale_std)
        self.bias_m = rng.standard_normal(n_cameras) * spec.incidence_bias_m

    def pixel_offsets(self, k: int, pix: Array, width: int, height: int) -> Array:
        """``(N, 2)`` residual distortion of camera ``k`` at true pixels ``(N, 2)``, px."""
        phi = _modes(pix, width, height, self.spec.distortion_residual_order)
        return np.einsum("nab,xab->nx", phi, self.coefficients[k])

    def pixel_variance(self, pix: Array, width: int, height: int) -> Array:
        """``(N,)`` expected variance of the field per image axis at pixels, px^2."""
        phi = _modes(pix, width, height, self.spec.distortion_residual_order)
        phi[:, 0, 0] = 0.0
        return self.spec.coefficient_std() ** 2 * np.sum(phi**2, axis=(1, 2))

    def biased_points(self, k: int, points_rig: Array, normals_rig: Array, centre: Array) -> Array:
        """Where camera ``k`` sees the targets' centroids ``(N, 3)`` (rig frame), m."""
        sin_t, e = incidence_geometry(points_rig, normals_rig, centre)
        return points_rig + (self.bias_m[k] * sin_t)[:, None] * e


def projection_jacobian(camera: PinholeCamera, points_rig: Array) -> Array:
    """``(N, 2, 3)`` pixel change per rig-frame displacement of the points (pinhole), px/m."""
    pc = camera.to_camera(points_rig)
    z = pc[:, 2]
    f = camera.K[0, 0]
    j = np.zeros((pc.shape[0], 2, 3))
    j[:, 0, 0] = f / z
    j[:, 0, 2] = -f * pc[:, 0] / z**2
    j[:, 1, 1] = f / z
    j[:, 1, 2] = -f * pc[:, 1] / z**2
    r_cam_ref = camera.T_camera_ref[:3, :3]
    return j @ r_cam_ref


def nonrigid_covariance(
    state: RigErrorState,
    cameras: list,
    points_rig: Array,
    normals_rig: Array,
    sensitivity: Array,
    mask: NDArray[np.bool_],
) -> Array:
    """``(N, 3, 3)`` expected covariance of the three sources at triangulated points, m^2.

    ``C = sum_c G_c (sigma_field^2(u_c) I + sigma_beta^2 sin^2 theta_c J_c e_c e_c^T J_c^T)
    G_c^T + scale_std^2 X X^T`` with ``G_c`` the triangulation's sensitivity to camera ``c``'s
    pixels and ``J_c`` its projection Jacobian.
    """
    spec = state.spec
    n = points_rig.shape[0]
    out = spec.scale_std**2 * np.einsum("ni,nj->nij", points_rig, points_rig)
    for c, cam in enumerate(cameras):
        pix = cam.project(points_rig)
        var = state.pixel_variance(pix, cam.width, cam.height)
        s = var[:, None, None] * np.eye(2)[None]
        if spec.incidence_bias_m > 0.0:
            centre = cam.center
            sin_t, e = incidence_geometry(points_rig, normals_rig, centre)
            je = np.einsum("nij,nj->ni", projection_jacobian(cam, points_rig), e) * sin_t[:, None]
            s = s + spec.incidence_bias_m**2 * np.einsum("ni,nj->nij", je, je)
        g = sensitivity[:, c]
        contrib = g @ s @ np.swapaxes(g, 1, 2)
        out = out + np.where(mask[:, c, None, None], contrib, 0.0)
    return out.reshape(n, 3, 3)
