"""The laser tracker's per-reading noise model and drift, as functions of a :class:`TrackerConfig`.

Noise model (per reading). The tracker measures range ``r`` with its interferometer/ADM and two
angles with its encoders; each standard deviation is the config's ``mpe_to_sigma * (a + b r)``
(:meth:`TrackerConfig.sigma_range` along the beam, :meth:`TrackerConfig.sigma_transverse` in
both transverse directions; data-sheet figures in :mod:`sim.tracker`). A reading is
``(r + e_r, az + e_t1 / (r cos el), el + e_t2 / r)`` in spherical coordinates, converted exactly
to Cartesian; its first-order covariance is :func:`calib.uncertainty.spherical_to_cartesian_cov`
(several times wider across the beam than along it: at 2 m, 6.1 um along and 13.5 um across).
With ``TrackerConfig.errors`` set, only the fraction ``errors.random_fraction`` of each sigma is
random per reading (:func:`random_covariance`); the readings then come from
:func:`sim.tracker.readings` instead of :func:`readings`.

Optional drift (off by default): a systematic range scale change (air temperature: about
1 ppm/K in the refractive index; ``drift_range_ppm_per_hour``) and an azimuth creep
(``drift_azimuth_urad_per_hour``), both growing linearly with the time stamp of each point
(``start_time_s + i * seconds_per_point``). Drift is not in the returned covariance: like a real
instrument's, it is unknown to the user.

Frame: ``tracker`` (:mod:`sim.tracker`); SI units.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from calib.uncertainty import spherical_to_cartesian_cov
from sim.tracker._config import TrackerConfig

__all__ = ["random_covariance", "readings", "sigmas"]

Array = NDArray[np.float64]


def sigmas(points_tracker: ArrayLike, cfg: TrackerConfig) -> tuple[Array, Array]:
    """``(sigma_along, sigma_across)`` of one reading at points in the tracker frame, m.

    Args:
        points_tracker: ``(N, 3)`` or ``(3,)`` points in the tracker frame, m.
        cfg: the instrument specification.

    Returns:
        Two ``(N,)`` arrays: the whole 1-sigma budget along the beam and across it, m.
    """
    r = np.linalg.norm(np.atleast_2d(np.asarray(points_tracker, dtype=np.float64)), axis=1)
    return cfg.sigma_range(r), cfg.sigma_transverse(r)


def random_covariance(points_tracker: ArrayLike, cfg: TrackerConfig, repeats: int = 1) -> Array:
    """``(N, 3, 3)`` covariance of the random part of the mean of ``repeats`` readings, m^2.

    Args:
        points_tracker: ``(N, 3)`` or ``(3,)`` points in the tracker frame, m.
        cfg: the instrument specification; with ``cfg.errors`` each sigma is scaled by
            ``errors.random_fraction`` (the rest is the station's systematic part).
        repeats: readings averaged per point.
    """
    p = np.atleast_2d(np.asarray(points_tracker, dtype=np.float64))
    s_r, s_t = sigmas(p, cfg)
    if cfg.errors is not None:
        rho = cfg.errors.random_fraction
        s_r, s_t = rho * s_r, rho * s_t
    return spherical_to_cartesian_cov(p, s_r, s_t) / float(repeats)


def readings(
    cfg: TrackerConfig,
    p_true: Array,
    rng: np.random.Generator | None,
    repeats: int,
    *,
    noise: bool,
    start_time_s: float,
) -> Array:
    """``(N, repeats, 3)`` readings (tracker frame, m) without an error model (module docstring).

    Args:
        cfg: the instrument specification (``cfg.errors`` is not used here).
        p_true: ``(N, 3)`` true target centres in the tracker frame, m.
        rng: generator of the reading noise (may be ``None`` when ``noise`` is False).
        repeats: readings per point.
        noise: False leaves the drift only (no random draw).
        start_time_s: time stamp of the first point, s (drift only).

    Returns:
        The whole 1-sigma budget random per reading, in spherical coordinates around
        ``p_true``, plus the config's drift at each point's time stamp.
    """
    n = p_true.shape[0]
    # systematic drift (unknown to the user): range scale and azimuth creep
    t_h = (start_time_s + cfg.seconds_per_point * np.arange(n)) / 3600.0
    r = np.linalg.norm(p_true, axis=1)
    az = np.arctan2(p_true[:, 1], p_true[:, 0])
    el = np.arcsin(np.clip(p_true[:, 2] / r, -1.0, 1.0))
    r = r * (1.0 + cfg.drift_range_ppm_per_hour * 1e-6 * t_h)
    az = az + cfg.drift_azimuth_urad_per_hour * 1e-6 * t_h
    s_r, s_t = cfg.sigma_range(r), cfg.sigma_transverse(r)
    if noise:
        e = rng.standard_normal((n, repeats, 3))
    else:
        e = np.zeros((n, repeats, 3))
    rr = r[:, None] + s_r[:, None] * e[..., 0]
    cos_el = np.maximum(np.cos(el), 1e-9)
    aa = az[:, None] + s_t[:, None] * e[..., 1] / (r * cos_el)[:, None]
    ee = el[:, None] + s_t[:, None] * e[..., 2] / r[:, None]
    return np.stack(
        [rr * np.cos(ee) * np.cos(aa), rr * np.cos(ee) * np.sin(aa), rr * np.sin(ee)], axis=-1
    )
