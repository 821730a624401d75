"""Plan the paper's 80-point cube: points, one tool orientation, nominal-IK joint commands.

The paper's Table 2 prints its first four points, ``x = 895, 961, 1028, 1095`` mm at
``y = 30, z = 875``: a 200 mm edge in three steps of 66.7 mm, so the cube has 4 levels along x;
80 = 4 x 4 x 5 leaves 4 levels (66.7 mm) along y and 5 levels (50 mm) along z. Our first four
points are exactly the paper's, and the grid holds the cube's 8 corners, whose diagonals the
characteristic-line method uses. The tool keeps one orientation, set by the rule of the cell's
camera layout (:data:`sim.rig_layouts.TOOL_FACING`): in the default layout the flange z axis
(the direction the SMR faces) points at the tracker head and the tool is rolled about it until a
photogrammetry target (they face sideways, flange +-x and +-y) faces the camera rig; in the
first layout (``paper_2016_v1``) the flange z axis points towards the middle of the two sensors.
The joint commands come from :func:`calib.ik.solve` on the **nominal** model, as a real
controller would compute them; the robot then goes where its true geometry takes it.

Every length here is in metres (base frame) unless a name says ``_mm``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from calib import ik
from calib import transforms as tf
from calib.errors import CalibError
from calib.units import MM, MM_PER_M
from models.kr5_arc import FIXTURE_TARGETS, HOME_Q
from scenarios.errors import ScenarioInputError
from scenarios.pipeline.paper_cube import CUBE_CORNER_MM, CUBE_EDGE_MM, CUBE_GRID
from sim.cell import Cell
from sim.rig_layouts import RIG_LAYOUTS

__all__ = [
    "PHOTO_NORMALS",
    "TARGET_OFFSETS",
    "CubePlan",
    "UnreachableCubeError",
    "cube_points",
    "facing_rotation",
    "plan_cube",
    "plan_paper_cube",
    "roll_towards",
    "sensor_position_world",
    "tool_orientation",
    "transfer_points",
]

Array = NDArray[np.float64]

#: Fixture target name -> its offset on the flange, m.
TARGET_OFFSETS: dict[str, Array] = {
    t.name: np.asarray(t.offset, dtype=np.float64) for t in FIXTURE_TARGETS
}


#: Photogrammetry target name -> its normal in the flange frame (all at right angles to flange z).
PHOTO_NORMALS: dict[str, Array] = {
    t.name: np.asarray(t.normal, dtype=np.float64)
    for t in FIXTURE_TARGETS
    if t.kind == "photogrammetry"
}


class UnreachableCubeError(CalibError, ValueError):
    """The cube (or a station-transfer point) cannot be reached by the nominal model."""


@dataclass(frozen=True)
class CubePlan:
    """A planned point set: where the target should go and the commands that send it there.

    Attributes:
        points_base: ``(N, 3)`` target positions, base frame, m.
        orientation: ``(3, 3)`` the fixed flange rotation ``R_base_flange``.
        q_cmd: ``(N, 6)`` joint commands from nominal-model IK, rad.
        ik: the :class:`calib.ik.IKResult` behind ``q_cmd``.
    """

    points_base: Array
    orientation: Array
    q_cmd: Array
    ik: Any


def cube_points(corner_m: ArrayLike, edge_m: float, grid: Sequence[int] = CUBE_GRID) -> Array:
    """Grid points of an axis-aligned cube, x varying fastest, then y, then z.

    Args:
        corner_m: ``(3,)`` the corner with the smallest coordinates, base frame, m.
        edge_m: edge length, m.
        grid: number of levels along x, y, z (each >= 2; the corners are included).

    Returns:
        ``(gx * gy * gz, 3)`` points, m.
    """
    c = np.asarray(corner_m, dtype=np.float64)
    axes = [c[k] + np.linspace(0.0, edge_m, int(grid[k])) for k in range(3)]
    z, y, x = np.meshgrid(axes[2], axes[1], axes[0], indexing="ij")
    return np.stack([x.ravel(), y.ravel(), z.ravel()], axis=1)


def facing_rotation(direction: ArrayLike, up: ArrayLike = (0.0, 0.0, 1.0)) -> Array:
    """A flange rotation ``R_base_flange`` whose z axis points along ``direction``.

    The flange x axis is horizontal (``up x z``, normalised) and y completes the right-handed
    frame, so the tool is not rolled about its own axis. ``direction`` must not be parallel to
    ``up``.

    Returns:
        ``(3, 3)`` rotation, columns the flange axes in the base frame.
    """
    z = np.asarray(direction, dtype=np.float64)
    z = z / np.linalg.norm(z)
    x = np.cross(np.asarray(up, dtype=np.float64), z)
    if np.linalg.norm(x) < 1e-6:
        raise ScenarioInputError(
            f"direction {z.tolist()} is parallel to up: choose another up vector"
        )
    x /= np.linalg.norm(x)
    return np.stack([x, np.cross(z, x), z], axis=1)


def plan_cube(
    cell: Cell, points_base: Array, orientation: Array, *, target: str = "smr"
) -> ik.IKResult:
    """Joint commands that put ``target`` on every point with one flange orientation.

    IK runs on the controller's nominal model (:func:`calib.ik.solve`), seeded at the home pose
    so that the arm keeps the shoulder-front, elbow-up configuration.

    Raises:
        UnreachableCubeError: a point is out of reach within the joint limits (the message names
            the point, its position in mm and how far out of reach it is, and what to change).
    """
    try:
        return ik.solve(
            cell.nominal,
            points_base,
            TARGET_OFFSETS[target],
            orientations=orientation,
            seed=HOME_Q,
        )
    except ik.UnreachableTargetError as exc:
        at_mm = np.round(exc.position_m * MM_PER_M, 1).tolist()
        raise UnreachableCubeError(
            f"cube unreachable: point {exc.index} at {at_mm} mm (base frame) is "
            f"{exc.distance_m * MM_PER_M:.1f} mm outside the KR 5 arc's reach with "
            f"the fixed tool orientation ({len(exc.indices)} of {len(points_base)} points "
            f"unreachable); move the cube (corner_mm / --cube-corner) or shrink it "
            f"(edge_mm / --cube-edge)"
        ) from exc
    except ik.ConfigurationFlipError as exc:
        raise UnreachableCubeError(
            f"cube unreachable in one arm configuration: point {exc.index} needs a "
            f"{'/'.join(exc.flipped)} flip; move or shrink the cube"
        ) from exc


def transfer_points(cube: Array) -> Array:
    """Five common points for the station transfer, base frame, m.

    Four corners of the cube's mid-height square stretched by 50 mm outwards and the top centre
    raised by 50 mm: spread, not coplanar, not collinear (the paper warns against collinear
    common points), and inside the reach with the same tool orientation.
    """
    lo, hi = cube.min(axis=0), cube.max(axis=0)
    mid = 0.5 * (lo + hi)
    pad = 0.05
    return np.array(
        [
            [lo[0] - pad, lo[1] - pad, mid[2]],
            [hi[0] + pad, lo[1] - pad, mid[2] - pad],
            [hi[0] + pad, hi[1] + pad, mid[2]],
            [lo[0] - pad, hi[1] + pad, mid[2] + pad],
            [mid[0], mid[1], hi[2] + pad],
        ]
    )


def sensor_position_world(sensor: Any) -> Array:
    """A representative position of a sensor in the world: tracker head or mean camera centre."""
    if hasattr(sensor, "head_position"):
        return np.asarray(sensor.head_position, dtype=np.float64)
    if hasattr(sensor, "camera_centers_world"):
        return np.mean(np.asarray(sensor.camera_centers_world(), dtype=np.float64), axis=0)
    return np.asarray(sensor.T_world_rig, dtype=np.float64)[:3, 3]


def _mean_direction(cell: Cell, centre_base: Array, sensors: Sequence[Any]) -> Array:
    """Mean of the unit vectors from ``centre_base`` to each sensor, base frame (not unit).

    Planned as a user plans: with the base as installed (:attr:`sim.cell.Cell.
    T_world_base_planned`), not with its unknown mounting tilt.
    """
    t_base_world = tf.inverse(cell.T_world_base_planned)
    dirs = []
    for s in sensors:
        d = tf.apply(t_base_world, sensor_position_world(s)) - centre_base
        dirs.append(d / np.linalg.norm(d))
    return np.mean(dirs, axis=0)


def roll_towards(
    orientation: Array, direction: ArrayLike, normals: dict[str, Array] | None = None
) -> tuple[Array, str]:
    """Roll a flange rotation about its z axis until a target's normal faces ``direction``.

    The targets' normals lie at right angles to flange z, so a roll turns each of them in the
    plane at right angles to it; the target that needs the smallest roll is chosen and turned
    onto the part of ``direction`` in that plane (a roll is joint 6 alone: the arm's
    reach and posture do not change).

    Args:
        orientation: ``(3, 3)`` ``R_base_flange``.
        direction: ``(3,)`` where the target should face, base frame.
        normals: target name -> normal in the flange frame (default :data:`PHOTO_NORMALS`).

    Returns:
        ``(R_base_flange rolled, name of the target that faces direction)``.

    Raises:
        ValueError: ``direction`` is (nearly) along flange z: no roll makes a side target face
            it.
    """
    normals = PHOTO_NORMALS if normals is None else normals
    d_flange = np.asarray(orientation, dtype=np.float64).T @ np.asarray(direction, dtype=float)
    if np.hypot(d_flange[0], d_flange[1]) < 1e-6 * np.linalg.norm(d_flange):
        raise ScenarioInputError(
            "direction is along the flange z axis: no roll turns a target to it"
        )
    want = np.arctan2(d_flange[1], d_flange[0])
    rolls = {
        name: (want - np.arctan2(n[1], n[0]) + np.pi) % (2.0 * np.pi) - np.pi
        for name, n in normals.items()
    }
    name = min(rolls, key=lambda k: (abs(rolls[k]), k))
    return orientation @ tf.rot_z(rolls[name]), name


def tool_orientation(
    cell: Cell,
    points_base: Array,
    *,
    sensors: Sequence[Any] | None = None,
    roll_to: Sequence[Any] | None = None,
) -> Array:
    """The fixed flange rotation of a point set.

    The flange z axis (the SMR) points along the mean of the unit vectors from the points'
    centroid to each of ``sensors`` (tracker head; camera rig: the mean of its camera
    centres), the flange x axis horizontal; with ``roll_to``, the tool is then rolled about
    flange z until a photogrammetry target faces the mean direction to those sensors
    (:func:`roll_towards`).

    Without ``sensors``, the rule of the cell's camera layout
    (:data:`sim.rig_layouts.TOOL_FACING`) decides: ``"tracker"`` (the default layout):
    the SMR faces the tracker and a target is rolled to the rig; ``"sensors"`` (the first
    layout, ``surround``): the SMR faces the mean of the tracker and the rig.

    Returns:
        ``(3, 3)`` ``R_base_flange``.
    """
    if sensors is None:
        if RIG_LAYOUTS[cell.config.rig_layout].tool_facing == "tracker":
            sensors, roll_to = (cell.tracker,), (cell.camera_rig,)
        else:
            sensors = (cell.tracker, cell.camera_rig)
    centre = points_base.mean(axis=0)
    orientation = facing_rotation(_mean_direction(cell, centre, tuple(sensors)))
    if roll_to:
        orientation, _ = roll_towards(orientation, _mean_direction(cell, centre, tuple(roll_to)))
    return orientation


def plan_paper_cube(
    cell: Cell,
    *,
    corner_mm: Sequence[float] = CUBE_CORNER_MM,
    edge_mm: float = CUBE_EDGE_MM,
    grid: Sequence[int] = CUBE_GRID,
    sensors: Sequence[Any] | None = None,
) -> CubePlan:
    """The paper's cube (or one like it) planned for ``cell``: points, orientation, commands.

    Args:
        cell: the virtual cell (its nominal model plans; its sensors set the orientation).
        corner_mm: the cube's first corner, base frame, mm.
        edge_mm: the cube's edge, mm.
        grid: levels along x, y, z.
        sensors: the sensors the tool faces (default: the rule of the cell's layout,
            :func:`tool_orientation`).

    Raises:
        UnreachableCubeError: a point is out of reach with the one orientation.
    """
    points = cube_points(np.asarray(corner_mm, dtype=np.float64) * MM, edge_mm * MM, grid)
    orientation = tool_orientation(cell, points, sensors=sensors)
    result = plan_cube(cell, points, orientation)
    return CubePlan(points, orientation, result.q, result)
