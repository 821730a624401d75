"""The camera rig's systematic error at measured points, split into common mode and the rest.

The rig's calibration error (:class:`sim.camera.RigCalibrationErrorModel`) and its non-rigid
systematic errors (``_error_model.py``) are drawn once per rig; their effect on the
triangulated points is strongly correlated across the working volume (about 92 % of the
calibration part is a rigid motion of the whole reconstruction). An estimator needs the rigid
part as one common-mode covariance of the rig frame and the remainder per point
(:mod:`sim.common_mode`). :func:`rig_common_mode` estimates both as the instrument's expected
uncertainty over rigs of the same specification: it rebuilds ``draws`` rigs with the cell rig's
configuration and pose but their own calibration draws, lets each image the same poses without
noise (the cell rig's visibility, found once by its ray casts, then
:func:`sim.camera.exact_points` per drawn rig: projection, undistortion and
triangulation only), and splits the errors of the triangulated points against the true ones.

The draws use their own seed (:data:`RIG_PRIOR_SEED`), not the cell's: this is what a rig of
that class reports, not what this rig's draw did. 48 draws put the second moments' relative
standard error near ``sqrt(2 / 48) = 20 %``; a draw costs about 2 ms at the 80-point cube (the
visibility, about 7 ms, is found once; measuring each drawn rig with its own ray casts cost
0.9 s per cube).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from calib import transforms as tf
from sim.camera._measure import exact_points
from sim.camera._rig import CameraRig
from sim.camera._visibility import camera_visibility
from sim.common_mode import split_second_moments
from sim.errors import SimInputError

if TYPE_CHECKING:
    from sim.robot import SimRobot


__all__ = ["RIG_PRIOR_DRAWS", "RIG_PRIOR_SEED", "rig_common_mode"]

Array = NDArray[np.float64]

#: Rigs drawn (module docstring).
RIG_PRIOR_DRAWS = 48
#: Seed of the rigs' draws.
RIG_PRIOR_SEED = 20161012


def rig_common_mode(
    rig: CameraRig,
    robot: SimRobot,
    q_cmd: ArrayLike,
    target: str,
    *,
    draws: int = RIG_PRIOR_DRAWS,
    seed: int = RIG_PRIOR_SEED,
) -> tuple[Array, Array]:
    """``(per_point (N, 3, 3) m^2, common (6, 6))`` of the rig's systematic error at poses.

    Args:
        rig: the cell's rig (its configuration and pose are reused, not its draws).
        robot: the :class:`sim.robot.SimRobot` holding the target at ``q_cmd``.
        q_cmd: ``(N, 6)`` the measured poses (every one measured by the rig), rad.
        target: the fixture target imaged (its true positions, the errors' reference, come
            from ``robot``).
        draws: rigs drawn.
        seed: seed of the draws.

    Returns:
        The non-rigid remainder's second moment per point and the common rigid motion's
        (``(phi, c)`` about the rig origin, rotation first), over the drawn rigs.

    Raises:
        ValueError: a drawn rig does not see every pose (the poses must be ones the rig saw).
    """
    q = np.array(q_cmd, dtype=np.float64, ndmin=2)
    positions_w, normals_w = (
        a[target] for a in robot.target_positions_and_normals(q, frame="world")
    )
    truth = tf.apply(rig.T_rig_world, positions_w)
    mask, _, positions_w = camera_visibility(rig, robot, q, target, positions_w, normals_w)
    errors = np.empty((int(draws), q.shape[0], 3))
    for k, child in enumerate(np.random.SeedSequence(seed).spawn(int(draws))):
        g_cal, g_sys = (np.random.default_rng(s) for s in child.spawn(2))
        other = CameraRig(
            rig.config,
            rig.T_world_rig,
            rng=g_cal,
            errors_rng=g_sys,
            name=rig.name,
            working_volume_world=None,
        )
        points, valid = exact_points(other, positions_w, normals_w, mask)
        if not np.all(valid):
            raise SimInputError(
                f"rig_common_mode: a rig of the same layout missed {int(np.sum(~valid))} of "
                f"{valid.size} poses; pass only the poses the rig measured"
            )
        errors[k] = points - truth
    return split_second_moments(truth, errors)
