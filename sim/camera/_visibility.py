"""Which cameras of the rig see a fixture target, and why the others do not.

A camera sees a target when the target is in front of it, its image falls inside the image
(``image_margin_px`` from the border), its normal is within ``incidence_limit_deg`` of the line
to the camera, and the line of sight is not blocked by the robot (``mj_ray``, through
:func:`sim.sensors_common.line_of_sight`). The reasons are checked in that order and the first
that fails is reported.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from calib import transforms as tf
from calib.units import to_deg
from sim.sensors_common import line_of_sight

if TYPE_CHECKING:
    from sim.camera._rig import CameraRig
    from sim.robot import SimRobot


__all__ = ["camera_visibility", "incidence_angles_deg"]

Array = NDArray[np.float64]

#: A target closer than this to a camera's image plane (camera z, m) counts as behind it.
_MIN_DEPTH_M = 0.05


def camera_visibility(
    rig: CameraRig, robot: SimRobot, q_cmd: Array, target: str, pos_w: Array, nrm_w: Array
) -> tuple[NDArray[np.bool_], NDArray[np.str_], Array]:
    """Per-camera visibility of ``target`` at each pose.

    Args:
        rig: a :class:`sim.camera.CameraRig`.
        robot: a :class:`sim.robot.SimRobot` (its scene is ray-cast).
        q_cmd: ``(N, 6)`` commanded joint angles, rad.
        target: the fixture target's name.
        pos_w: ``(N, 3)`` the target's true world positions, m.
        nrm_w: ``(N, 3)`` its true world normals.

    Returns:
        ``(mask (N, C), why (N, C) str, pos_w)``; ``why`` is ``""`` where visible, else e.g.
        ``"occluded by link4"``, ``"outside image"``, ``"incidence 75 deg > 70 deg"``.
    """
    cfg = rig.config
    gid = robot.target_geom_id(target)
    n = pos_w.shape[0]
    centres = rig.camera_centers_world()
    pr = tf.apply(rig.T_rig_world, pos_w)
    why = np.full((n, len(rig.cameras)), "", dtype=object)
    for c, cam in enumerate(rig.cameras):
        front = cam.to_camera(pr)[:, 2] > _MIN_DEPTH_M
        pix = np.full((n, 2), np.nan)
        pix[front] = cam.project(pr[front])
        inside = front & cam.in_image(pix, cfg.image_margin_px)
        to_cam = centres[c] - pos_w
        cos_i = np.einsum("ni,ni->n", nrm_w, to_cam) / np.linalg.norm(to_cam, axis=1)
        ang = to_deg(np.arccos(np.clip(cos_i, -1.0, 1.0)))
        why[~front, c] = "behind camera"
        why[front & ~inside, c] = "outside image"
        steep = inside & (ang > cfg.incidence_limit_deg)
        for i in np.flatnonzero(steep):
            why[i, c] = f"incidence {ang[i]:.0f} deg > {cfg.incidence_limit_deg:g} deg"
    need_ray = why == ""
    rows = np.flatnonzero(np.any(need_ray, axis=1))
    q_true = robot.deflected(q_cmd) if rows.size else None  # cached with the positions
    for i in rows:
        robot.set_configuration(q_cmd[i], q_true=q_true[i])
        for c in np.flatnonzero(need_ray[i]):
            blocker = line_of_sight(robot.model, robot.data, centres[c], pos_w[i], gid)
            if blocker:
                why[i, c] = f"occluded by {blocker}"
    return why == "", why.astype(str), pos_w


def incidence_angles_deg(rig: CameraRig, pos_w: Array, nrm_w: Array) -> Array:
    """``(N, C)`` angle between each target normal and the line to each camera, deg."""
    to_cam = rig.camera_centers_world()[None] - pos_w[:, None]
    cos_i = np.einsum("nci,ni->nc", to_cam, nrm_w) / np.linalg.norm(to_cam, axis=2)
    return to_deg(np.arccos(np.clip(cos_i, -1.0, 1.0)))
