"""A proven bound on how far a target lies outside a 6R arm's reach (spherical wrist).

:func:`outside_reach` lets :func:`calib.ik.solve` skip the retries of targets that the link
lengths alone prove unreachable.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from calib import transforms as tf
from calib.kinematics import KinematicModel

__all__ = ["outside_reach"]

Array = NDArray[np.float64]


#: Link parameters that must vanish for axes 4, 5 and 6 to meet in one point (spherical wrist).
_WRIST_ZERO = ((3, 2), (4, 1), (4, 2))  # (row, column of dh): a_4, d_5, a_5


def _wrist_centre_in_flange(model: KinematicModel) -> Array | None:
    """The wrist centre in flange coordinates, or ``None`` if the wrist is not spherical.

    With ``a_4 = a_5 = d_5 = 0`` and ``beta_4 = beta_5 = 0`` the axes of joints 4, 5 and 6 meet
    at the origin ``o_4 = o_5`` of D-H frame 4 (``A_i = Rz Tz(d) Tx(a) Rx Ry``: ``o_4`` lies on
    axis 4 and ``o_5 = o_4`` on axis 5). The flange is ``F_5 Rz(q_6 + theta_6) C tool`` with
    ``C = Tz(d_6) Tx(a_6) Rx(alpha_6) Ry(beta_6)`` constant, so ``o_5`` has the fixed flange
    coordinates ``(C tool)^{-1} 0``.
    """
    if model.n_joints != 6:
        return None
    beta = np.asarray(model.beta)
    if any(model.dh[i, j] != 0.0 for i, j in _WRIST_ZERO) or beta[3] != 0.0 or beta[4] != 0.0:
        return None
    _, d, a, al = model.dh[5]
    c = tf.homogeneous(tf.rot_x(al) @ tf.rot_y(beta[5]), [a, 0.0, d])
    return tf.inverse(c @ model.tool)[:3, 3]


def outside_reach(
    model: KinematicModel,
    positions: ArrayLike,
    p_flange: ArrayLike,
    rotations: ArrayLike | None,
    tol: float = 0.0,
) -> Array:
    """A proven lower bound on how far each target lies outside the arm's reach (m), else 0.

    For a 6R arm with a spherical wrist (:func:`_wrist_centre_in_flange`) the target fixes the
    wrist centre ``w = x - R (p_flange - c)`` (``c`` the wrist centre in flange coordinates;
    without an orientation ``w`` lies anywhere on the sphere of radius ``|p_flange - c|`` about
    ``x``). In D-H frame 0, ``o_1 = Rz(q_1 + theta_1) (a_1, 0, d_1)`` runs on a circle, and by the
    triangle inequality over links 2 to 4, for every ``q`` (limits ignored)::

        L_min <= |o_4 - o_1| <= L_max = sqrt(d_2^2 + a_2^2) + |d_3| + |v_3|,
        v_3 = a_3 x + d_4 Rx(alpha_3) Ry(beta_3) z,

        L_min = max(0, sqrt(d_2^2 + a_2^2) - |d_3| - |v_3|, |v_3| - |d_3| - sqrt(d_2^2 + a_2^2))

    (``|o_2 - o_1| = sqrt(d_2^2 + a_2^2)`` exactly; ``o_4 - o_2 = R_2 (d_3 z + Rz(q_3 +
    theta_3) v_3)``). A target whose wrist centre is farther than ``L_max`` from every point of
    the circle, or nearer than ``L_min`` to all of them, cannot be reached: the return value is
    that gap, less ``tol (1 + |p_flange - c|)``: the most that a solution within ``tol`` (m and
    rad) could move the wrist centre. It is 0 wherever the bound proves nothing, and everywhere
    for other arms.
    """
    positions = np.atleast_2d(np.asarray(positions, dtype=np.float64))
    p_flange = np.asarray(p_flange, dtype=np.float64)
    if rotations is not None:
        rotations = np.asarray(rotations, dtype=np.float64).reshape(-1, 3, 3)
    n_t = positions.shape[0]
    c = _wrist_centre_in_flange(model)
    if c is None:
        return np.zeros(n_t)
    dh = model.dh
    beta3 = float(np.asarray(model.beta)[2])
    upper = float(np.hypot(dh[1, 1], dh[1, 2]))
    v3 = np.array([dh[2, 2], 0.0, 0.0]) + dh[3, 1] * (tf.rot_x(dh[2, 3]) @ tf.rot_y(beta3))[:, 2]
    fore, d3 = float(np.linalg.norm(v3)), abs(float(dh[2, 1]))
    l_max = upper + d3 + fore
    l_min = max(0.0, upper - d3 - fore, fore - d3 - upper)
    arm = p_flange - c
    lever = float(np.linalg.norm(arm))
    slack = tol * (1.0 + lever)
    if rotations is None:
        w, slack = positions, slack + lever
    else:
        w = positions - np.einsum("nij,j->ni", rotations, arm)
    base_inv = tf.inverse(model.base)
    w0 = w @ base_inv[:3, :3].T + base_inv[:3, 3]
    rho, z = np.hypot(w0[:, 0], w0[:, 1]), w0[:, 2] - dh[0, 1]
    r1 = abs(float(dh[0, 2]))
    nearest = np.hypot(rho - r1, z)  # distance from w to the circle of o_1
    farthest = np.hypot(rho + r1, z)
    gap = np.maximum(nearest - slack - l_max, l_min - farthest - slack)
    return np.maximum(gap, 0.0)
