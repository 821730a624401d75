"""The covariances ``ml`` needs to be consistent on the cube: robot, sensor, common mode.

``ml`` (:mod:`calib.registration.ml`) maps the robot's nominal points (source, base frame) onto
a sensor's measurements (target, sensor frame). Its covariance is right only if it knows every
error the two point sets carry (issue 13):

* **The nominal points** carry the uncalibrated robot's positioning error (about a millimetre;
  the error budget's prior, :func:`sim.robot_prior.nominal_point_errors`). Most of it is common
  to the cube's points: the rigid part of the error field moves the estimate and is passed as a
  common mode (carried into the sensor frame, :func:`sim.common_mode.map_common_to_target`);
  the non-rigid remainder is the per-point ``source_cov``.
* **The sensor's systematic error**: the tracker's per-station part
  (:func:`sim.tracker_errors.common_mode_split`) or the rig's calibration and non-rigid errors
  (:func:`sim.camera_common_mode.rig_common_mode`), likewise split; ``target_cov`` is the
  random part (averaged over the repeats) plus the non-rigid remainder.

The common modes change ``ml``'s covariance, not its estimate; ``source_cov`` changes its
weights. Switched off (``CellConfig.ml_covariances``, off in ``legacy()``) ``ml`` gets the
sensor's per-point covariance only, as before.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from calib import transforms as tf
from calib.registration import register
from sim.camera import rig_common_mode
from sim.cell import Cell, nominal_point_errors
from sim.common_mode import (
    map_common_to_target,
    motion_carrier,
    rigid_fit,
    split_second_moments,
)
from sim.tracker import common_mode_split, parameter_std, systematic_jacobian

__all__ = ["MlCovariances", "ml_covariances", "transfer_covariances"]

Array = NDArray[np.float64]

#: Floor on a per-point covariance, m^2 (1 nm): keeps a set without random error (a noise-free
#: sensor, a robot without error) positive definite, far below every modelled source.
_FLOOR_M2 = 1e-18


@dataclass(frozen=True)
class MlCovariances:
    """What ``ml`` gets for one sensor's registration (SI, module docstring).

    Attributes:
        source_cov: ``(N, 3, 3)`` the nominal points' non-rigid robot error, base frame, m^2.
        target_cov: ``(N, 3, 3)`` the measurements' random part plus the sensor's non-rigid
            systematic part, sensor frame, m^2.
        target_common_cov: ``(6, 6)`` the common rigid motion of the sensor frame (rotation
            rad^2 first): the sensor's own plus the robot's, carried into the sensor frame.
        robot_common_cov: ``(6, 6)`` the robot's common part alone, base frame.
        sensor_common_cov: ``(6, 6)`` the sensor's common part alone.
    """

    source_cov: Array
    target_cov: Array
    target_common_cov: Array
    robot_common_cov: Array
    sensor_common_cov: Array

    def kwargs(self) -> dict[str, Array]:
        """Keyword arguments of :func:`calib.registration.register` (``method="ml"``)."""
        return {
            "source_cov": self.source_cov,
            "target_cov": self.target_cov,
            "target_common_cov": self.target_common_cov,
        }


def _floored(cov: Array) -> Array:
    return 0.5 * (cov + np.swapaxes(cov, -1, -2)) + _FLOOR_M2 * np.eye(3)


def _sensor_split(
    cell: Cell, name: str, sensor: Any, measurement: Any, q_cmd: Array, idx: NDArray[np.int64]
) -> tuple[Array, Array]:
    """``(per-point target cov, sensor common (6, 6))`` of one sensor's measured points."""
    pts = measurement.points[idx]
    if measurement.cov_random is None or measurement.cov_systematic is None:
        return measurement.cov[idx], np.zeros((6, 6))  # all random: nothing common
    random = measurement.cov_random[idx]
    if name == "tracker":
        per_point, common = common_mode_split(pts, sensor.config)
    else:
        per_point, common = rig_common_mode(sensor, cell.robot, q_cmd[idx], measurement.target)
    return random + per_point, common


def ml_covariances(
    cell: Cell,
    name: str,
    sensor: Any,
    measurement: Any,
    q_cmd: Array,
    nominal: Array,
) -> MlCovariances:
    """The covariances of ``ml`` for one sensor's cube (module docstring).

    Args:
        cell: the virtual cell (its configuration gives the robot's prior).
        name: ``"tracker"`` or ``"camera_rig"``.
        sensor: the cell's :class:`sim.tracker.LaserTracker` or :class:`sim.camera_rig.CameraRig`.
        measurement: its :class:`sim.measurement.Measurement` of the target at ``q_cmd``.
        q_cmd: ``(N, 6)`` the commands, in the order visited, rad.
        nominal: ``(N, 3)`` the target's nominal positions (base frame), m.

    Returns:
        :class:`MlCovariances` over the measured points (``measurement.valid_points()``).
    """
    pts, _, idx = measurement.valid_points()
    errors = nominal_point_errors(cell.config, q_cmd)[measurement.target][:, idx]
    src_pp, robot_common = split_second_moments(nominal[idx], errors)
    target_pp, sensor_common = _sensor_split(cell, name, sensor, measurement, q_cmd, idx)
    first = register(nominal[idx], pts, "svd")  # first order is enough to carry the common mode
    carried = map_common_to_target(robot_common, tf.homogeneous(first.rotation, first.translation))
    return MlCovariances(
        source_cov=_floored(src_pp),
        target_cov=_floored(target_pp),
        target_common_cov=carried + sensor_common,
        robot_common_cov=robot_common,
        sensor_common_cov=sensor_common,
    )


def transfer_covariances(
    tracker1: Any, tracker2: Any, station1: Array, station2: Array, repeats: int
) -> dict[str, Array] | None:
    """``ml``'s covariances for the station transfer (one tracker, two stations), or ``None``.

    Both stations carry the same instrument's systematic parameters ``theta`` (it was moved,
    not exchanged), so the rigid parts of their errors are one common mode of the result: with
    ``A_1 theta`` the rigid motion of station 1's points (its frame) and ``A_2 theta`` station
    2's, the estimate ``T_2_1`` is off by ``(A_2 - G A_1) theta`` in station 2's frame (``G``
    carries a station-1 motion into station 2, :func:`sim.common_mode.map_common_to_target`).
    Per point: the random part of the ``repeats`` readings' mean plus the non-rigid remainder.

    Args:
        tracker1: the tracker at station 1 (its ``config.errors`` set, else ``None`` returns).
        tracker2: the same instrument at station 2.
        station1: ``(K, 3)`` the points measured from station 1, its frame, m.
        station2: ``(K, 3)`` the same points from station 2, m.
        repeats: readings averaged per point.

    Returns:
        ``{"source_cov", "target_cov", "target_common_cov"}`` for :func:`register`.
    """
    if tracker1.config.errors is None or tracker2.config.errors is None:
        return None
    var = parameter_std(tracker1.config) ** 2
    parts = []
    for pts in (station1, station2):
        theta, res = rigid_fit(pts, np.moveaxis(systematic_jacobian(pts), 2, 0))
        per_point = np.einsum("k,kni,knj->nij", var, res, res)
        parts.append((theta, per_point))
    first = register(station1, station2, "svd")
    g = motion_carrier(tf.homogeneous(first.rotation, first.translation))
    net = parts[1][0] - parts[0][0] @ g.T  # (14, 6): A_2 - G A_1 per parameter
    common = np.einsum("k,ki,kj->ij", var, net, net)
    return {
        "source_cov": _floored(tracker1.random_covariance_at(station1, repeats) + parts[0][1]),
        "target_cov": _floored(tracker2.random_covariance_at(station2, repeats) + parts[1][1]),
        "target_common_cov": 0.5 * (common + common.T),
    }
