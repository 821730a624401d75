"""The robot cell in a Rerun recording: frames, robot shapes and poses, cameras and their images.

Part of the recording helpers (conventions in :mod:`scenarios.recording`, the public path of
every name here). The 3D scene lives under ``world/``, in metres, right-handed z up; robot links are
``world/robot/<body>``: their shapes are logged once (static) in the body frame from the MuJoCo
model's geoms, their poses on the ``pose`` timeline (:func:`log_robot_shapes`,
:func:`log_body_poses`). Cameras are pinhole frusta in OpenCV's frame (:func:`log_pinhole`) with
their rendered images, JPEG-compressed, as children (:func:`log_camera_image`). :data:`PALETTE`
names the colours every scenario uses for the cell's parts and its point clouds.
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np
import rerun as rr
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "JPEG_QUALITY",
    "PALETTE",
    "log_body_poses",
    "log_camera_image",
    "log_frame",
    "log_pinhole",
    "log_robot_shapes",
    "wxyz_to_xyzw",
]

Array = NDArray[np.float64]

#: Named colours (RGB) used consistently across scenarios.
PALETTE: dict[str, tuple[int, int, int]] = {
    "nominal": (70, 130, 255),  # blue: where the robot believes the target is
    "measured": (255, 140, 0),  # orange: what a sensor measured, in its frame
    "registered": (40, 200, 90),  # green: measured points carried into the base frame
    "robot": (190, 190, 200),
    "tracker": (230, 60, 60),
    "camera_rig": (160, 90, 220),
    "beam": (255, 40, 40),
    "base": (120, 120, 120),
}


def wxyz_to_xyzw(q: ArrayLike) -> Array:
    """MuJoCo quaternions ``(w, x, y, z)`` to Rerun's ``(x, y, z, w)`` order (vectorised)."""
    q = np.asarray(q, dtype=np.float64)
    return np.concatenate([q[..., 1:], q[..., :1]], axis=-1)


def _transform3d(rotation: Array, translation: ArrayLike) -> rr.Transform3D:
    """Rerun transform of a rotation matrix ``(3, 3)`` and a translation ``(3,)`` (m)."""
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(rotation, dtype=np.float64).reshape(9))
    return rr.Transform3D(translation=translation, quaternion=wxyz_to_xyzw(quat))


def log_frame(
    rec: rr.RecordingStream,
    path: str,
    transform: ArrayLike,
    *,
    axis_length: float = 0.2,
    static: bool = True,
) -> None:
    """Log a frame as a transform (parent -> ``path``) with RGB axes of ``axis_length`` metres.

    Args:
        rec: the recording.
        path: entity path of the frame, e.g. ``"world/tracker"``.
        transform: ``(4, 4)`` pose of the frame in its parent entity's frame (``T_parent_frame``).
        axis_length: length of the drawn x (red), y (green), z (blue) axes, metres.
        static: log once for all times (otherwise on the current time).
    """
    t = np.asarray(transform, dtype=np.float64)
    rec.log(
        path,
        _transform3d(t[:3, :3], t[:3, 3]),
        rr.TransformAxes3D(axis_length),
        static=static,
    )


#: Rerun archetype and fixed arguments of each kind of geom :func:`log_robot_shapes` draws, in
#: logging order (``<body path>/<kind>``).
_SHAPE_ARCHETYPES: dict[str, tuple[type, dict[str, str]]] = {
    "capsules": (rr.Capsules3D, {}),
    "cylinders": (rr.Cylinders3D, {}),
    "boxes": (rr.Boxes3D, {"fill_mode": "solid"}),
    "ellipsoids": (rr.Ellipsoids3D, {"fill_mode": "solid"}),
}


def log_robot_shapes(
    rec: rr.RecordingStream,
    model: mujoco.MjModel,
    body_ids: Sequence[int],
    *,
    root: str = "world/robot",
    color: tuple[int, int, int] = PALETTE["robot"],
) -> dict[int, str]:
    """Log each body's geoms (capsule, box, cylinder, sphere, ellipsoid) statically in body frames.

    MuJoCo's geom sizes: capsule/cylinder ``(radius, half_length)`` along the geom's z;
    box half-sizes; sphere radius. A Rerun capsule runs from its origin along +z for
    ``length``, so its origin is the geom centre minus ``half_length`` along the geom's z.
    Geoms of other types (planes, meshes, height fields) are skipped.

    Args:
        rec: the recording.
        model: the compiled MuJoCo model.
        body_ids: the bodies to draw (e.g. the robot's links).
        root: entity path under which ``<root>/<body_name>`` entities are made.
        color: RGB of the shapes (geom rgba is used when it is not MuJoCo's default grey).

    Returns:
        ``{body_id: entity_path}`` for :func:`log_body_poses`.
    """
    paths: dict[int, str] = {}
    for b in body_ids:
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, int(b)) or f"body{b}"
        path = f"{root}/{name}"
        paths[int(b)] = path
        geoms = [g for g in range(model.ngeom) if model.geom_bodyid[g] == b]
        shapes: dict[str, dict[str, list]] = {kind: {} for kind in _SHAPE_ARCHETYPES}
        for g in geoms:
            gtype = int(model.geom_type[g])  # numpy.int32 never equals an mjtGeom member
            size = model.geom_size[g]
            pos = np.array(model.geom_pos[g])
            quat_wxyz = np.array(model.geom_quat[g])
            rot = np.zeros(9)
            mujoco.mju_quat2Mat(rot, quat_wxyz)
            z_axis = rot.reshape(3, 3)[:, 2]
            rgba = model.geom_rgba[g]
            col = (
                tuple(int(c * 255) for c in rgba[:3])
                if not np.allclose(rgba, [0.5, 0.5, 0.5, 1.0])
                else color
            )
            if gtype == mujoco.mjtGeom.mjGEOM_CAPSULE:
                kind = "capsules"
                fields = {
                    "lengths": 2 * size[1],
                    "radii": size[0],
                    "translations": pos - size[1] * z_axis,
                }
            elif gtype == mujoco.mjtGeom.mjGEOM_CYLINDER:
                kind = "cylinders"
                fields = {"lengths": 2 * size[1], "radii": size[0], "centers": pos}
            elif gtype == mujoco.mjtGeom.mjGEOM_BOX:
                kind, fields = "boxes", {"half_sizes": size[:3], "centers": pos}
            elif gtype in (mujoco.mjtGeom.mjGEOM_SPHERE, mujoco.mjtGeom.mjGEOM_ELLIPSOID):
                half = np.full(3, size[0]) if gtype == mujoco.mjtGeom.mjGEOM_SPHERE else size[:3]
                kind, fields = "ellipsoids", {"half_sizes": half, "centers": pos}
            else:
                continue
            fields |= {"quaternions": wxyz_to_xyzw(quat_wxyz), "colors": col}
            for key, value in fields.items():
                shapes[kind].setdefault(key, []).append(value)
        for kind, (archetype, extra) in _SHAPE_ARCHETYPES.items():
            if shapes[kind]:
                rec.log(f"{path}/{kind}", archetype(**shapes[kind], **extra), static=True)
    return paths


def log_body_poses(
    rec: rr.RecordingStream,
    data: mujoco.MjData,
    paths: dict[int, str],
    *,
    T_parent_world: ArrayLike | None = None,
) -> None:
    """Log the current world pose of every body in ``paths`` (after ``mj_forward``/kinematics).

    Args:
        rec: the recording, with its time already set (``rec.set_time("pose", sequence=k)``).
        data: MuJoCo data holding ``xpos``/``xquat``.
        paths: ``{body_id: entity_path}`` from :func:`log_robot_shapes`.
        T_parent_world: pose of MuJoCo's world in the entities' parent frame; identity when
            the robot entities hang under ``world/``.
    """
    t_pw = np.eye(4) if T_parent_world is None else np.asarray(T_parent_world, dtype=np.float64)
    for b, path in paths.items():
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, data.xquat[b])
        r = t_pw[:3, :3] @ rot.reshape(3, 3)
        p = t_pw[:3, :3] @ data.xpos[b] + t_pw[:3, 3]
        rec.log(path, _transform3d(r, p))


def log_pinhole(
    rec: rr.RecordingStream,
    path: str,
    K: ArrayLike,
    resolution: tuple[int, int],
    T_parent_camera: ArrayLike,
    *,
    image_plane_distance: float = 0.3,
    color: tuple[int, int, int] = PALETTE["camera_rig"],
) -> None:
    """Log a camera as a pinhole frustum (static).

    The camera frame follows OpenCV (x right, y down, z forward = Rerun's ``RDF``); for a
    MuJoCo camera (x right, y up, looking along -z) pass ``cam_xmat @ diag(1, -1, -1)``.

    Args:
        rec: the recording.
        path: the camera entity (its 2D children, e.g. ``path + "/targets"``, are in pixels).
        K: ``(3, 3)`` intrinsic matrix in pixels.
        resolution: ``(width, height)`` in pixels.
        T_parent_camera: ``(4, 4)`` pose of the OpenCV camera frame in the parent entity.
        image_plane_distance: how far (m) the frustum is drawn in the 3D view.
        color: frustum colour.
    """
    t = np.asarray(T_parent_camera, dtype=np.float64)
    rec.log(
        path,
        _transform3d(t[:3, :3], t[:3, 3]),
        rr.Pinhole(
            image_from_camera=np.asarray(K, dtype=np.float64),
            resolution=[float(resolution[0]), float(resolution[1])],
            camera_xyz=rr.ViewCoordinates.RDF,
            image_plane_distance=image_plane_distance,
            color=color,
        ),
        static=True,
    )


#: JPEG quality of the camera images in a recording: about 13 kB for a 612 x 512 render (about
#: 120 kB each stored raw), sharp enough to see the targets.
JPEG_QUALITY = 80


def log_camera_image(
    rec: rr.RecordingStream,
    path: str,
    rgb: NDArray[np.uint8],
    *,
    jpeg_quality: int = JPEG_QUALITY,
) -> None:
    """Log one camera image at the stream's current time, JPEG-compressed.

    Args:
        rec: the recording.
        path: the image entity, a child of the camera's pinhole entity; an image rendered
            smaller than the camera's sensor is scaled onto its pixels by a static
            ``rr.Transform3D(scale=...)`` on this entity, logged once by the caller.
        rgb: ``(H, W, 3)`` uint8 image, rows from the top.
        jpeg_quality: 1..100.
    """
    rec.log(path, rr.Image(np.ascontiguousarray(rgb)).compress(jpeg_quality=jpeg_quality))
