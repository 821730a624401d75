"""Helpers shared by the virtual sensors: line-of-sight ray casts and station geometry.

Line of sight: a ray from the sensor (tracker head, camera centre) to the target's centre is cast
with ``mujoco.mj_ray`` through the geoms of the robot, the fixture and the floor (geom groups
0 and 2). The targets themselves (group 1, a few mm across) are not cast against: mutual
shading of the small targets on the fixture is not modelled (an earlier fixture layout put
``photo_3`` on the SMR's own normal, where it blocked every tracker beam).
The sensors' own display geoms sit in :data:`SENSOR_GEOM_GROUP` and are not cast against
either. The target is visible if nothing
is hit, or the first hit lies no more than ``mount_tolerance_m`` before the target centre (the
fixture face the target sits on).
"""

from __future__ import annotations

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from calib import transforms as tf
from sim.errors import SimInputError

__all__ = [
    "RAY_GEOM_GROUPS",
    "SENSOR_GEOM_GROUP",
    "add_sensor_body",
    "check_measure_args",
    "check_pose",
    "line_of_sight",
    "look_at",
    "make_display_only",
]

Array = NDArray[np.float64]

#: Geom group of the sensors' display geoms (tracker head, camera housings): never ray-cast.
SENSOR_GEOM_GROUP = 3
#: Geom groups a line of sight is tested against (floor 0, robot and fixture 2).
RAY_GEOM_GROUPS = np.array([1, 0, 1, 0, 0, 0], dtype=np.uint8)


def add_sensor_body(spec: mujoco.MjSpec, name: str, T_world_body: ArrayLike) -> mujoco.MjsBody:
    """Add a fixed body named ``name`` at pose ``T_world_body`` (``(4, 4)``, world frame, m)."""
    t = np.asarray(T_world_body, dtype=np.float64)
    body = spec.worldbody.add_body(name=name)
    body.pos = t[:3, 3]
    body.quat = tf.matrix_to_quaternion(t[:3, :3])
    return body


def make_display_only(geom: mujoco.MjsGeom) -> None:
    """Display-only sensor geom: :data:`SENSOR_GEOM_GROUP` (never ray-cast), no contact or mass."""
    geom.group = SENSOR_GEOM_GROUP
    geom.contype = 0
    geom.conaffinity = 0
    geom.mass = 0.0


def check_pose(value: ArrayLike, name: str) -> Array:
    """Validate a ``(4, 4)`` rigid transform (proper rotation, finite, last row 0 0 0 1)."""
    t = np.asarray(value, dtype=np.float64)
    if t.shape != (4, 4) or not np.all(np.isfinite(t)):
        raise SimInputError(f"{name}: expected a finite (4, 4) transform, got shape {t.shape}")
    r = t[:3, :3]
    if (
        not np.allclose(r @ r.T, np.eye(3), atol=1e-9)
        or np.linalg.det(r) <= 0
        or not np.allclose(t[3], [0, 0, 0, 1])
    ):
        raise SimInputError(
            f"{name}: not a rigid transform (rotation must be orthonormal with det +1, last row "
            "0 0 0 1); build it with calib.transforms.homogeneous"
        )
    return t.copy()


def check_measure_args(
    q_cmd: ArrayLike, repeats: int, rng: np.random.Generator | None, *, noise: bool
) -> Array:
    """Validate the arguments every sensor's ``measure`` takes.

    Args:
        q_cmd: ``(N, 6)`` or ``(6,)`` commanded joint angles, rad.
        repeats: readings (images) per point, an integer >= 1.
        rng: random generator; required when ``noise`` is True.
        noise: whether the measurement draws noise.

    Returns:
        ``(N, 6)`` float64 joint angles, rad (a single pose becomes ``N = 1``).

    Raises:
        ValueError: naming ``q_cmd``, ``repeats`` or ``rng``.
    """
    q = np.asarray(q_cmd, dtype=np.float64)
    if q.ndim == 1:
        q = q[None]
    if q.ndim != 2 or q.shape[1] != 6 or not np.all(np.isfinite(q)):
        raise SimInputError(
            f"q_cmd: expected finite joint angles of shape (N, 6) or (6,) in rad, got "
            f"{np.shape(q_cmd)}"
        )
    if not isinstance(repeats, int | np.integer) or repeats < 1:
        raise SimInputError(f"repeats must be an integer >= 1, got {repeats!r}")
    if noise and not isinstance(rng, np.random.Generator):
        raise SimInputError("rng: pass a numpy.random.Generator (or noise=False)")
    return q


def line_of_sight(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    origin: ArrayLike,
    point: ArrayLike,
    target_geom: int,
    *,
    mount_tolerance_m: float = 2e-3,
) -> str:
    """Cast the sight line from ``origin`` to ``point`` (world, m) in the current MuJoCo state.

    Args:
        model: compiled model.
        data: data after ``mj_forward`` (geom poses current).
        origin: ``(3,)`` sensor position, world frame.
        point: ``(3,)`` target centre, world frame.
        target_geom: geom id of the target (a hit on it means visible).
        mount_tolerance_m: hits this close before the target centre count as the target's mount.

    Returns:
        ``""`` if the line is clear, else the name of the body that blocks it.
    """
    o = np.asarray(origin, dtype=np.float64)
    p = np.asarray(point, dtype=np.float64)
    vec = p - o
    length = float(np.linalg.norm(vec))
    if length == 0.0:
        return "sensor origin"
    unit = vec / length
    geomid = np.array([-1], dtype=np.int32)
    dist = mujoco.mj_ray(model, data, o, unit, RAY_GEOM_GROUPS, 1, -1, geomid)
    g = int(geomid[0])
    if g < 0 or dist < 0 or g == target_geom or dist >= length - mount_tolerance_m:
        return ""
    body = int(model.geom_bodyid[g])
    name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, body)
    geom_name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g)
    if body == 0:
        return geom_name or "a static geom"
    return name or f"geom {g}"


def look_at(position: ArrayLike, target: ArrayLike, up: ArrayLike = (0.0, 0.0, 1.0)) -> Array:
    """``(4, 4)`` pose of an OpenCV camera (x right, y down, z forward) at ``position``.

    The camera's z axis points at ``target``; its x axis is horizontal (``z x up``).
    """
    c = np.asarray(position, dtype=np.float64)
    z = np.asarray(target, dtype=np.float64) - c
    z /= np.linalg.norm(z)
    x = np.cross(z, np.asarray(up, dtype=np.float64))
    if np.linalg.norm(x) < 1e-9:
        raise SimInputError("look_at: viewing direction is parallel to 'up'; tilt the camera")
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return tf.homogeneous(np.stack([x, y, z], axis=1), c)
