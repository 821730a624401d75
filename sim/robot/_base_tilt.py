"""The robot base's mounting tilt: a foundation that is not perfectly level.

A floor-mounted robot stands on a foundation or mounting plate that is levelled only to some
tolerance, so its base frame is tilted against gravity by a small rotation about two
horizontal axes, fixed for the installation (drawn once per seed). Gravity in the base frame is
then tilted, and the joints' gravity torques (joint 1's too, which a level base never loads)
and the sag directions follow. The laser tracker and the camera rig are levelled (a tracker's
level sensor, a motion-capture calibration's ground plane), so a registration between them and
the base has to absorb the tilt.

Model: ``T_world_base = [R_tilt R_0, p_0]`` with ``(R_0, p_0)`` the nominal placement and
``R_tilt = exp([w]x)``, ``w = (w_x, w_y, 0)``, ``w_x, w_y ~ N(0, sigma^2)`` in the world
(gravity) frame: a rotation about the base origin on the floor. MuJoCo's gravity stays along
world ``-z``, which puts it along ``-R_tilt^T z`` in the base frame.

Size ``sigma`` (:data:`DEFAULT_BASE_TILT_STD_RAD`, 0.25 mrad = 0.25 mm/m per axis, about
52 arc-seconds; the total tilt's RMS is 0.35 mrad). Basis, an assumption: KUKA's assembly
instructions ask for a level, even mounting surface (foundation or mounting base) without a
levelling figure in the documents we could consult; ordinary floor-mounted machinery is
levelled with a spirit level to some 0.1 to 1 mm/m (precision machine tools to 0.02 to
0.04 mm/m), and 0.25 mm/m at 1 sigma is a middle value of that range. Units SI.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from calib import transforms as tf
from calib.units import ARCSEC
from sim.errors import SimInputError

__all__ = [
    "DEFAULT_BASE_TILT_STD_RAD",
    "base_tilt_budget_entry",
    "draw_base_tilt",
    "tilted_base_pose",
]

Array = NDArray[np.float64]

#: Tilt of the robot base against gravity per horizontal axis, 1 sigma, rad (0.25 mm/m).
#: Basis: assumption, the middle of spirit-level levelling of floor-mounted machinery
#: (0.1-1 mm/m); KUKA's instructions require a level foundation without a figure (module doc).
DEFAULT_BASE_TILT_STD_RAD = 0.25e-3


def draw_base_tilt(rng: np.random.Generator, std_rad: float = DEFAULT_BASE_TILT_STD_RAD) -> Array:
    """``(3,)`` rotation vector ``w = (w_x, w_y, 0)`` of the tilt (world frame), rad.

    Always draws two normals from ``rng``, so the stream's use does not depend on the size.
    """
    if not isinstance(rng, np.random.Generator):
        raise SimInputError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
    if not (math.isfinite(std_rad) and std_rad >= 0):
        raise SimInputError(f"std_rad must be a finite tilt >= 0 in rad, got {std_rad!r}")
    w = rng.standard_normal(2) * float(std_rad)
    return np.array([w[0], w[1], 0.0])


def tilted_base_pose(base_pose: ArrayLike, tilt_rotvec: ArrayLike) -> Array:
    """``(4, 4)`` ``T_world_base`` of a base placed at ``base_pose`` and tilted by the rotvec.

    The tilt turns the base about its own origin (where it stands on the floor), about axes of
    the world frame: ``R = exp([w]x) R_0``, ``p = p_0``.
    """
    m = np.array(base_pose, dtype=np.float64)
    w = np.asarray(tilt_rotvec, dtype=np.float64)
    if (
        m.shape != (4, 4)
        or w.shape != (3,)
        or not (np.all(np.isfinite(m)) and np.all(np.isfinite(w)))
    ):
        raise SimInputError(
            f"base_pose must be a finite (4, 4) transform and tilt_rotvec a finite (3,) rotation "
            f"vector in rad, got {m.shape} and {w.shape}"
        )
    out = m.copy()
    out[:3, :3] = tf.rotvec_to_matrix(w) @ m[:3, :3]
    return out


def base_tilt_budget_entry(std_rad: float = DEFAULT_BASE_TILT_STD_RAD) -> dict[str, object]:
    """The tilt's row of the error budget (size in arc-seconds per axis, 1 sigma)."""
    return {
        "source": "robot base mounting tilt against gravity, per horizontal axis",
        "size": std_rad / ARCSEC,
        "unit": "arcsec (1 sigma; 0.25 mm/m)",
        "basis": "assumption: spirit-level levelling of floor-mounted machinery, 0.1 to 1 mm/m; "
        "KUKA's assembly instructions ask for a level foundation without a figure; the "
        "levelled tracker and rig see it, the registration absorbs it",
    }
