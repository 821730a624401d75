"""Derivatives of a serial chain's moving point, computed from its D-H frames.

Each elementary factor of a D-H row is a screw: a rotation about a unit axis ``u`` through
``o`` moves a point ``p`` by ``u x (p - o)`` per radian, a translation along ``u`` by ``u`` per
metre (:mod:`calib.kinematics`). Both functions are public in :mod:`calib.kinematics`; the IK
solver calls :func:`joint_jacobian_from_frames` with the frames it has at hand.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from calib import transforms as tf

__all__ = ["joint_jacobian_from_frames", "parameter_jacobian_from_frames"]

Array = NDArray[np.float64]


def joint_jacobian_from_frames(frames: Array, points: Array) -> Array:
    """``(N, 3, n)`` point Jacobian ``z_{i-1} x (p - o_{i-1})`` (m/rad) from computed frames.

    The one implementation behind :meth:`KinematicModel.joint_jacobian` and the IK solver,
    which has the frames and points at hand already.

    Args:
        frames: ``(N, n + 1, 4, 4)`` D-H frames ``0..n`` in the reference frame
            (:meth:`KinematicModel.frames`).
        points: ``(N, 3)`` positions of the moving point in the reference frame, m.
    """
    z = frames[:, :-1, :3, 2]
    o = frames[:, :-1, :3, 3]
    return tf.cross(z, points[:, None, :] - o).transpose(0, 2, 1)


def parameter_jacobian_from_frames(frames: Array, points: Array, beta: Array) -> Array:
    """``(N, 3, 5 n + 6)`` point Jacobian w.r.t. the link and base parameters, from frames.

    The math behind :meth:`calib.kinematics.KinematicModel.parameter_jacobian` (columns in
    :attr:`~calib.kinematics.KinematicModel.parameter_names` order). Per link ``i``, with ``F``
    frame ``i-1`` and ``G = F Rz Tz`` (so ``x_G`` is the common normal) and ``o_i`` the origin
    of frame ``i``:

    * ``theta_i``: ``z_F x (p - o_F)``;  ``d_i``: ``z_F``;  ``a_i``: ``x_G``;
    * ``alpha_i``: ``x_G x (p - o_i)``;  ``beta_i``: ``y_i x (p - o_i)``;
    * base rotation vector (left perturbation): ``-[p]x``; base translation: ``I``.

    Args:
        frames: ``(N, n + 1, 4, 4)`` D-H frames ``0..n`` in the reference frame.
        points: ``(N, 3)`` positions of the moving point in the reference frame, m.
        beta: ``(n,)`` the rows' ``beta_i``, rad.
    """
    p = points
    n = frames.shape[1] - 1
    cb, sb = np.cos(beta), np.sin(beta)
    f_prev, f_next = frames[:, :-1], frames[:, 1:]
    z_f = f_prev[..., :3, 2]
    o_f = f_prev[..., :3, 3]
    o_i = f_next[..., :3, 3]
    y_i = f_next[..., :3, 1]
    # x_G = R_i Ry(-beta) e_x = R_i (cos b, 0, sin b)
    x_g = f_next[..., :3, 0] * cb[:, None] + f_next[..., :3, 2] * sb[:, None]
    rel_f = p[:, None, :] - o_f
    rel_i = p[:, None, :] - o_i
    cols = np.empty((p.shape[0], n, 5, 3))
    cols[:, :, 0] = tf.cross(z_f, rel_f)
    cols[:, :, 1] = z_f
    cols[:, :, 2] = x_g
    cols[:, :, 3] = tf.cross(x_g, rel_i)
    cols[:, :, 4] = tf.cross(y_i, rel_i)
    jac = np.empty((p.shape[0], 3, 5 * n + 6))
    jac[:, :, : 5 * n] = cols.reshape(p.shape[0], 5 * n, 3).transpose(0, 2, 1)
    jac[:, :, 5 * n : 5 * n + 3] = -tf.skew(p)
    jac[:, :, 5 * n + 3 :] = np.eye(3)
    return jac
