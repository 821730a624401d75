"""Evaluate: command targets with a calibrated model, measure them, and score the errors.

Three errors per target (m), each against the commanded target in the base frame:

* ``err_sensor``: what the sensor sees: the measured point carried into the base frame by the
  method's registration, minus the target (the paper's quantity);
* ``err_true``: the simulator's true reflector position in the true base frame minus the
  target; it also holds the part of the base-frame estimate that position data cannot
  determine (rotation about and shift along axis 1), which no method can see;
* ``err_noise_free``: the true position seen through the method's registration (what a
  noise-free sensor would report).

The sensor is the laser tracker measuring the SMR by default; ``sensor="camera_rig"`` with a
photogrammetry ``target`` scores the camera rig end to end, in its own frame (the registration
then gives ``T_base_camera``; :func:`measure_points` is the one measuring call of both).
:meth:`Evaluation.stats` turns them into the results' millimetres.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from calib import transforms as tf
from calib.compensation import compensate
from calib.units import MM_PER_M
from scenarios.errors import ScenarioInputError
from scenarios.pipeline import poses as poses_mod
from scenarios.pipeline.calibration import Calibrated
from sim.cell import Cell
from sim.measurement import Measurement

__all__ = [
    "SENSOR_NAMES",
    "Evaluation",
    "command",
    "command_sets",
    "evaluate",
    "measure_points",
    "sensor_of",
]

Array = NDArray[np.float64]

#: The sensors that can measure a calibration or an evaluation, and their default target.
SENSOR_NAMES: dict[str, str | None] = {"tracker": "smr", "camera_rig": None}


def _target(sensor: str, target: str | None) -> str:
    if sensor not in SENSOR_NAMES:
        raise ScenarioInputError(f"sensor must be one of {tuple(SENSOR_NAMES)}, got {sensor!r}")
    name = SENSOR_NAMES[sensor] if target is None else target
    if name is None:
        raise ScenarioInputError(f"sensor {sensor!r} needs its target named (e.g. 'photo_2')")
    return name


def sensor_of(cell: Cell, sensor: str) -> Any:
    """The cell's sensor object of that name (``cell.tracker`` or ``cell.camera_rig``)."""
    _target(sensor, "any")
    return cell.tracker if sensor == "tracker" else cell.camera_rig


def measure_points(
    cell: Cell, q: Array, *, sensor: str = "tracker", target: str | None = None, repeats: int = 20
) -> Measurement:
    """Measure one target at the commands ``q`` (already visited) with one sensor, its frame.

    The tracker measures the SMR (``target`` ``None``); the camera rig the named
    photogrammetry target, a point seen by fewer than two cameras coming back missing
    (``valid`` False, NaN).

    Raises:
        ValueError: an unknown sensor, or the rig without a target.
    """
    name = _target(sensor, target)
    if sensor == "tracker":
        return cell.measure_tracker(q, repeats=repeats, target=name)
    return cell.measure_camera(q, repeats=repeats, targets=(name,))[name]


@dataclass
class Evaluation:
    """Targets commanded with one model and measured: errors per target, m."""

    q: Array
    measured_base: Array  # (N, 3) sensor points carried into the base frame (NaN if missed)
    truth_base: Array  # (N, 3) true positions, true base frame
    err_sensor: Array  # (N,) |measured_base - target| (NaN if missed)
    err_true: Array  # (N,) |truth_base - target|
    err_noise_free: Array  # (N,) |T_base_tracker_est @ truth_tracker - target|
    ik_failures: int

    def stats(self) -> dict[str, Any]:
        """RMS, mean, max in mm of each error kind.

        Besides the historical names (``rms_mm`` what the sensor sees, ``true_*`` in the true
        base frame, ``noise_free_*``), the same figures under the names users read first:
        ``world_rms_mm`` / ``world_mean_mm`` / ``world_max_mm`` is the error in the frame the
        user works in: the true target position in the sensor frame against the commanded
        target in the sensor frame (``T_base_sensor_est^-1`` of the base-frame target). It
        equals the noise-free figure, since a rigid map keeps distances. ``base_frame_rms_mm``
        (and ``_mean_mm``, ``_max_mm``) is the error in the simulator's true base frame, which
        also holds the gauge position data cannot see (results ``gauge``).
        """
        out: dict[str, Any] = {"n_measured": int(np.sum(np.isfinite(self.err_sensor)))}
        for name, e in (
            ("", self.err_sensor),
            ("true_", self.err_true),
            ("noise_free_", self.err_noise_free),
        ):
            rms, mean, worst = _rms_mean_max_mm(e)
            out[f"{name}rms_mm"] = rms
            out[f"{name}mean_error_mm"] = mean
            out[f"{name}max_mm"] = worst
        for name, e in (("world_", self.err_noise_free), ("base_frame_", self.err_true)):
            out[f"{name}rms_mm"], out[f"{name}mean_mm"], out[f"{name}max_mm"] = _rms_mean_max_mm(e)
        out["ik_failures"] = int(self.ik_failures)
        return out


def _rms_mean_max_mm(errors_m: Array) -> tuple[float | None, float | None, float | None]:
    """RMS, mean and max of the finite errors, mm (``None`` where there are none)."""
    v = errors_m[np.isfinite(errors_m)]
    if not v.size:
        return None, None, None
    return (
        float(np.sqrt(np.mean(v**2)) * MM_PER_M),
        float(np.mean(v) * MM_PER_M),
        float(np.max(v) * MM_PER_M),
    )


def evaluate(
    cell: Cell,
    q: Array,
    targets: Array,
    T_base_tracker: Array,
    repeats: int,
    ik_failures: int = 0,
    *,
    measured_tracker: Array | None = None,
    sensor: str = "tracker",
    target: str | None = None,
) -> Evaluation:
    """Command ``q``, measure with the sensor, and score against ``targets`` (base frame).

    Args:
        cell: the virtual cell.
        q: ``(N, 6)`` the compensated commands, rad.
        targets: ``(N, 3)`` the commanded target positions, base frame, m.
        T_base_tracker: ``(4, 4)`` the way's estimate of ``T_base_sensor``.
        repeats: readings per point.
        ik_failures: carried into :attr:`Evaluation.ik_failures`.
        measured_tracker: existing readings ``(N, 3)`` in the sensor frame (m) to reuse
            instead of measuring (NaN rows: not measured).
        sensor: ``"tracker"`` or ``"camera_rig"`` (:func:`measure_points`).
        target: the measured target (default the SMR; required for the rig).
    """
    name = _target(sensor, target)
    if measured_tracker is None:
        cell.visit(q)
        m = measure_points(cell, q, sensor=sensor, target=name, repeats=repeats)
        measured_tracker = m.points  # NaN where missed
    meas_base = tf.apply(T_base_tracker, measured_tracker)  # NaN rows stay NaN
    truth_world = cell.robot.target_positions(q, frame="world")[name]
    truth_base = tf.apply(tf.inverse(cell.T_world_base), truth_world)
    truth_sensor = cell.truth_in(sensor_of(cell, sensor), truth_world)
    nf = tf.apply(T_base_tracker, truth_sensor)
    return Evaluation(
        q=q,
        measured_base=meas_base,
        truth_base=truth_base,
        err_sensor=np.linalg.norm(meas_base - targets, axis=1),
        err_true=np.linalg.norm(truth_base - targets, axis=1),
        err_noise_free=np.linalg.norm(nf - targets, axis=1),
        ik_failures=ik_failures,
    )


def command(cal: Calibrated, ps: poses_mod.PoseSet) -> tuple[Array, int]:
    """Compensated joint commands for a pose set's targets on a calibrated model."""
    return command_sets(cal, {"poses": ps})["poses"]


def command_sets(
    cal: Calibrated, sets: Mapping[str, poses_mod.PoseSet]
) -> dict[str, tuple[Array, int]]:
    """:func:`command` of several pose sets in one IK batch: ``{name: (q, IK failures)}``.

    Every target is solved from its own nominal command, so each set's commands are those of
    its own batch (a retry seeds a failed target from a solved neighbour, which may then lie in
    another set); one batch costs a fraction of one per set.
    """
    names = list(sets)
    q_nom = np.concatenate([sets[k].q for k in names])
    res = compensate(
        cal.model,
        np.concatenate([sets[k].positions for k in names]),
        cal.target_offset,
        seed=q_nom,
        orientations=np.concatenate([sets[k].rotations for k in names]),
        raise_unreachable=False,
        on_flip="report",
    )
    q = res.q.copy()
    bad = ~np.asarray(res.converged, dtype=bool)
    lo, hi = cal.model.joint_limits.T
    bad |= ~np.all((q >= lo) & (q <= hi), axis=1)
    q[bad] = q_nom[bad]  # fall back to the nominal command, counted as an IK failure
    out: dict[str, tuple[Array, int]] = {}
    start = 0
    for k in names:
        stop = start + sets[k].q.shape[0]
        out[k] = q[start:stop], int(np.sum(bad[start:stop]))
        start = stop
    return out
