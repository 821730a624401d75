"""The argument checks of :class:`sim.robot.SimRobot` (types, base pose, joint stiffness)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from models.kr5_arc.mjcf import DEFAULT_STIFFNESS
from sim.errors import SimInputError
from sim.robot._error_model import RobotErrorModel
from sim.robot._perturbation import Perturbation
from sim.sensors_common import check_pose

__all__ = ["check_base_pose", "check_kinds", "check_stiffness"]

Array = NDArray[np.float64]

_N = 6


def check_base_pose(base_pose: ArrayLike | None) -> Array:
    """``T_world_base`` checked (a rigid ``(4, 4)``, m); ``None``: the identity."""
    if base_pose is None:
        return np.eye(4)
    return check_pose(base_pose, "base_pose (T_world_base)")


def check_kinds(
    perturbation: Perturbation | None, gravity: object, errors: RobotErrorModel | None
) -> tuple[Perturbation, RobotErrorModel]:
    """The perturbation and errors (``None``: zero, none), their types and gravity's checked."""
    if perturbation is None:
        perturbation = Perturbation.zero()
    if not isinstance(perturbation, Perturbation):
        raise SimInputError(
            f"perturbation must be a sim.robot.Perturbation or None, got "
            f"{type(perturbation).__name__}"
        )
    if not isinstance(gravity, bool | np.bool_):
        raise SimInputError(f"gravity must be True or False, got {gravity!r}")
    if errors is None:
        errors = RobotErrorModel.none()
    if not isinstance(errors, RobotErrorModel):
        raise SimInputError(
            f"errors must be a sim.robot.RobotErrorModel or None, got {type(errors).__name__}"
        )
    return perturbation, errors


def check_stiffness(stiffness: ArrayLike | None) -> Array:
    """A read-only ``(6,)`` joint stiffness (N m/rad, finite, > 0); ``None``: the default."""
    k = DEFAULT_STIFFNESS if stiffness is None else np.asarray(stiffness, dtype=np.float64)
    if k.shape != (_N,) or not np.all(np.isfinite(k)) or np.any(k <= 0):
        raise SimInputError(
            f"stiffness must be 6 finite values > 0 in N m/rad, got {np.asarray(stiffness)!r}"
        )
    k = k.copy()
    k.setflags(write=False)
    return k
