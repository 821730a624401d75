"""Method [19] of the paper: the base frame from single-axis rotations of the robot.

Joints are swept one at a time about a reference pose while the tracker follows the reflector;
circles are fitted and the base frame built from the axes (:mod:`calib.axis_registration`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from calib.axis import (
    AxisRegistration,
    AxisSweep,
    axis_sweep,
    register_by_axis_directions,
    register_by_axis_rotation,
)
from calib.units import to_rad
from models.kr5_arc import SMR_OFFSET
from scenarios.errors import ScenarioInputError, TooFewPointsError
from scenarios.pipeline import poses as poses_mod
from scenarios.pipeline.cube_plan import facing_rotation
from scenarios.pipeline.regions import REGIONS
from sim.cell import Cell

__all__ = ["AXIS_ORIGINS", "axis_rotation", "sweep_reference"]

#: How method [19] finds the base origin (see :func:`axis_rotation`).
AXIS_ORIGINS: tuple[str, ...] = ("perpendicular", "readings")

Array = NDArray[np.float64]


def sweep_reference(cell: Cell, facing: Array, chosen: poses_mod.PoseSet) -> Array:
    """Joint readings the sweeps start from: reflector at O's centre, facing the tracker.

    With the reflector aimed straight at the tracker, a sweep of +-span/2 turns it by at most
    span/2 from the beam, inside the acceptance cone. Falls back to the calibration pose
    nearest O's centre if that target is not reachable.
    """
    centre = REGIONS["O"].centre_m
    rot = facing_rotation(facing - centre)
    q, ok, _ = poses_mod.feasible_poses(cell.nominal, centre[None], rot[None])
    if ok[0]:
        return q[0]
    k = int(np.argmin(np.linalg.norm(chosen.positions - centre, axis=1)))
    return chosen.q[k]


def axis_rotation(
    cell: Cell,
    q_ref: Array,
    *,
    axes: tuple[int, ...],
    span_deg: float,
    points: int,
    repeats: int,
    origin: str = "perpendicular",
    sensor: str = "tracker",
    target: str | None = None,
) -> tuple[AxisRegistration, dict[int, AxisSweep]]:
    """Sweep joints about ``q_ref``, measure with the tracker, fit circles, build the frame.

    Args:
        cell: the virtual cell.
        q_ref: ``(6,)`` the joint readings the sweeps start from, rad.
        axes: the joints swept, one at a time.
        span_deg: the angle swept per joint, degrees.
        points: poses per sweep.
        repeats: tracker readings per pose.
        origin: ``"perpendicular"``: the frame built from axes 1 and 2's lines, the origin on
            their common perpendicular at the nominal ``d1``
            (:func:`calib.axis_registration.register_by_axis_rotation`); ``"readings"``: the
            paper's reading, the rotation from every swept axis's direction and the
            translation from the robot's own readings at the sweep poses
            (:func:`calib.axis_readings.register_by_axis_directions`).
        sensor: the sensor that follows the target (``"tracker"`` or ``"camera_rig"``); the
            registration is then ``T_base_sensor`` of that sensor.
        target: the target it follows (default the SMR; a photo target for the rig).
    """
    from scenarios.pipeline.calibration import TARGET_OFFSETS
    from scenarios.pipeline.evaluation import measure_points

    if origin not in AXIS_ORIGINS:
        raise ScenarioInputError(f"origin must be one of {AXIS_ORIGINS}, got {origin!r}")
    half = to_rad(span_deg) / 2.0
    lo, hi = cell.nominal.joint_limits.T
    sweeps: dict[int, AxisSweep] = {}
    for j in axes:
        centre = float(np.clip(q_ref[j - 1], lo[j - 1] + half, hi[j - 1] - half))
        q = axis_sweep(q_ref, j, centre + np.linspace(-half, half, points))
        cell.visit(q)
        m = measure_points(cell, q, sensor=sensor, target=target, repeats=repeats)
        pts, cov, idx = m.valid_points()
        if idx.size < 4:
            raise TooFewPointsError(
                f"method [19]: the {sensor} saw only {idx.size} of {len(q)} poses of the axis-{j} "
                f"sweep ({m.summary()}); lower --sweep-span or move the tracker"
            )
        sweeps[j] = AxisSweep(j, q[idx], pts, cov)
    if origin == "readings":
        offset = SMR_OFFSET if target is None else TARGET_OFFSETS[target]
        return register_by_axis_directions(sweeps, cell.nominal, offset), sweeps
    return register_by_axis_rotation(sweeps, cell.nominal), sweeps
