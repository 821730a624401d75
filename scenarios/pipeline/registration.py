"""Register: sensor frame to robot base from common points, scored against the simulator.

The cube registrations pair the robot's *nominal* target positions (base frame, where the
controller believes the target is) with a sensor's measurements (sensor frame), as the paper
does, with every method of :data:`calib.registration.METHODS`. Each registration is scored in
SI units by :class:`RegistrationScore`: residuals (what a user sees), the true rotation and
translation error of ``T_sensor_base`` and the true target registration error (TRE) over the
points, and the part of it the sensor alone causes (against the same method on noise-free
measurements of the same robot). :meth:`RegistrationScore.as_results` is the one place these
become millimetres and arc-seconds.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from calib import transforms as tf
from calib.registration import METHODS, Registration, register
from calib.units import ARCSEC_PER_RAD, MM_PER_M, to_deg
from scenarios.errors import TooFewPointsError

__all__ = [
    "RegistrationScore",
    "SensorRun",
    "analyse_sensor",
    "register_method",
    "registration_error",
    "registration_stats",
    "rotation_error_rad",
    "score_registration",
]

Array = NDArray[np.float64]


def rotation_error_rad(r_est: Array, r_true: Array) -> float:
    """Angle of ``R_est R_true^T``, rad."""
    return float(tf.rotation_angle(r_est @ r_true.T))


def registration_error(T_est: Array, T_true: Array) -> tuple[float, float]:
    """``(rotation angle rad, translation m)`` of ``T_est T_true^-1`` (same frames, 4 x 4)."""
    d = T_est @ tf.inverse(T_true)
    return float(tf.rotation_angle(d[:3, :3])), float(np.linalg.norm(d[:3, 3]))


@dataclass(frozen=True)
class RegistrationScore:
    """What one registration ``T_sensor_base`` achieved, SI units.

    Attributes:
        point_errors_m: ``(N,)`` ``|measured - transformed|`` per point, m.
        mean_delta_m: ``(3,)`` the mean of ``delta = measured - transformed``, sensor frame, m.
        rotation_error_rad: true rotation error of the estimate.
        translation_error_m: ``|t_est - t_true|``.
        tre_m: ``(N,)`` true target registration error over the source points, m.
        sensor_tre_m: ``(N,)`` difference from the noise-free reference, m, or ``None``.
    """

    point_errors_m: Array
    mean_delta_m: Array
    rotation_error_rad: float
    translation_error_m: float
    tre_m: Array
    sensor_tre_m: Array | None = None

    def as_results(self) -> dict[str, Any]:
        """JSON-ready figures, lengths in mm, angles in degrees and arc-seconds.

        Keys ``n_points, rms_mm, mean_mm, max_mm, mean_delta_mm (3), true_rotation_error_deg,
        true_rotation_error_arcsec, true_translation_error_mm, true_tre_rms_mm,
        true_tre_max_mm`` and, with a reference, ``sensor_tre_rms_mm``.
        """
        err, tre = self.point_errors_m, self.tre_m
        out = {
            "n_points": int(err.size),
            "rms_mm": float(np.sqrt(np.mean(err**2)) * MM_PER_M),
            "mean_mm": float(np.mean(err) * MM_PER_M),
            "max_mm": float(np.max(err) * MM_PER_M),
            "mean_delta_mm": (self.mean_delta_m * MM_PER_M).tolist(),
            "true_rotation_error_deg": float(to_deg(self.rotation_error_rad)),
            "true_rotation_error_arcsec": self.rotation_error_rad * ARCSEC_PER_RAD,
            "true_translation_error_mm": self.translation_error_m * MM_PER_M,
            "true_tre_rms_mm": float(np.sqrt(np.mean(tre**2)) * MM_PER_M),
            "true_tre_max_mm": float(np.max(tre) * MM_PER_M),
        }
        if self.sensor_tre_m is not None:
            out["sensor_tre_rms_mm"] = float(np.sqrt(np.mean(self.sensor_tre_m**2)) * MM_PER_M)
        return out


def score_registration(
    reg: Registration,
    T_true: Array,
    source_points: Array,
    *,
    reference: Registration | None = None,
) -> RegistrationScore:
    """Score a registration ``T_sensor_base`` against the simulator's truth.

    Args:
        reg: the registration (source: base-frame points, m).
        T_true: ``(4, 4)`` the true ``T_sensor_base``.
        source_points: ``(N, 3)`` base-frame points over which the TRE is evaluated, m.
        reference: the same method on noise-free measurements; its difference from ``reg``
            is the part of the error the sensor causes.
    """
    mapped = reg.apply(source_points)
    tre = np.linalg.norm(mapped - tf.apply(T_true, source_points), axis=1)
    sensor = None
    if reference is not None:
        sensor = np.linalg.norm(mapped - reference.apply(source_points), axis=1)
    return RegistrationScore(
        point_errors_m=reg.point_errors,
        mean_delta_m=np.mean(reg.residuals, axis=0),
        rotation_error_rad=rotation_error_rad(reg.rotation, T_true[:3, :3]),
        translation_error_m=float(np.linalg.norm(reg.translation - T_true[:3, 3])),
        tre_m=tre,
        sensor_tre_m=sensor,
    )


def registration_stats(
    reg: Registration,
    T_true: Array,
    source_points: Array,
    *,
    reference: Registration | None = None,
) -> dict[str, Any]:
    """:func:`score_registration` as the results' millimetre dictionary."""
    return score_registration(reg, T_true, source_points, reference=reference).as_results()


def register_method(
    method: str,
    src: Array,
    dst: Array,
    dst_cov: Array | None,
    *,
    ml_cov: Any = None,
) -> Registration:
    """``register(src, dst, method)``, with the covariances for ``ml``.

    Args:
        method: one of :data:`calib.registration.METHODS`.
        src: ``(N, 3)`` source points (the robot's nominal ones, base frame), m.
        dst: ``(N, 3)`` target points (a sensor's), m.
        dst_cov: ``(N, 3, 3)`` the target's per-point covariance, m^2, used by ``ml`` when
            ``ml_cov`` is not given.
        ml_cov: a :class:`scenarios.pipeline.ml_covariances.MlCovariances` (robot error at
            the source points, the sensor's per-point and common-mode parts), or ``None``.
    """
    if method == "ml" and ml_cov is not None:
        return register(src, dst, method, **ml_cov.kwargs())
    if method == "ml" and dst_cov is not None:
        return register(src, dst, method, target_cov=dst_cov)
    return register(src, dst, method)


def _time_per_call(
    method: str,
    src: Array,
    dst: Array,
    dst_cov: Array | None,
    calls: int,
    clock: Callable[[], float],
    ml_cov: Any = None,
) -> float:
    times = []
    for _ in range(calls):
        t0 = clock()
        register_method(method, src, dst, dst_cov, ml_cov=ml_cov)
        times.append(clock() - t0)
    return float(np.median(times))


@dataclass
class SensorRun:
    """One sensor's cube: its measurement, every method's registration and score (SI).

    Attributes:
        name: ``"tracker"`` or ``"camera_rig"``.
        target: the fixture target measured.
        measurement: the sensor's :class:`sim.measurement.Measurement`.
        nominal: ``(N, 3)`` base frame, where the controller believes the target is, m.
        truth: ``(N, 3)`` sensor frame, where the target really is, m.
        T_true: ``(4, 4)`` the true ``T_sensor_base``.
        index: rows measured.
        registrations: method -> registration of the measurements.
        references: method -> the same on the noise-free truth.
        scores: method -> :class:`RegistrationScore`.
        times_s: method -> median time per call, s (empty when not timed).
    """

    name: str
    target: str
    measurement: Any
    nominal: Array
    truth: Array
    T_true: Array
    index: NDArray[np.int64]
    registrations: dict[str, Registration]
    references: dict[str, Registration]
    scores: dict[str, RegistrationScore]
    times_s: dict[str, float]

    @property
    def stats(self) -> dict[str, dict[str, Any]]:
        """Every method's score in the results' units (:meth:`RegistrationScore.as_results`)."""
        return {m: s.as_results() for m, s in self.scores.items()}


def analyse_sensor(
    name: str,
    target: str,
    measurement: Any,
    nominal: Array,
    truth: Array,
    T_true: Array,
    *,
    timing_calls: int,
    clock: Callable[[], float],
    ml_cov: Any = None,
) -> SensorRun:
    """Register ``nominal`` (base) to ``measurement`` (sensor) with every method and score it.

    ``timing_calls`` calls per method give the median time per call in ``times_s``; ``0`` skips
    the timing (``times_s`` is then empty), for callers such as the Monte Carlo that do not
    report it. ``ml_cov`` (:class:`scenarios.pipeline.ml_covariances.MlCovariances` over the
    measured points) gives ``ml`` the robot's and the sensor's common-mode errors; ``None``:
    the measurement's per-point covariance only.

    Raises:
        TooFewPointsError: fewer than 3 points measured.
    """
    pts, cov, idx = measurement.valid_points()
    if idx.size < 3:
        raise TooFewPointsError(
            f"{name}: only {idx.size} of {len(nominal)} cube points measured "
            f"({measurement.summary()}); a registration needs at least 3: check the sensor "
            "station and the tool orientation"
        )
    src = nominal[idx]
    regs, refs, scores, times = {}, {}, {}, {}
    for method in METHODS:
        regs[method] = register_method(method, src, pts, cov, ml_cov=ml_cov)
        refs[method] = register_method(method, src, truth[idx], cov, ml_cov=ml_cov)
        scores[method] = score_registration(regs[method], T_true, src, reference=refs[method])
        if timing_calls > 0:
            times[method] = _time_per_call(method, src, pts, cov, timing_calls, clock, ml_cov)
    return SensorRun(
        name, target, measurement, nominal, truth, T_true, idx, regs, refs, scores, times
    )
