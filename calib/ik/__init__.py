"""Inverse kinematics on any :class:`calib.kinematics.KinematicModel`, batched over targets.

The one public import path of the package's names. The method (projected Levenberg-Marquardt,
the arm configuration's signs, the seeding and its retries, unreachable targets) is described in
:mod:`calib.ik._solve`; its parts: ``_lm.py`` (the batched LM core), ``_configuration.py``
(shoulder, elbow and wrist signs), ``_reach.py`` (the proven reach bound), ``_retries.py`` (solved
neighbours, continuation, the start grid, strict chaining) and ``errors.py``.
"""

from calib.ik._configuration import CONFIGURATION_NAMES, arm_configuration
from calib.ik._reach import outside_reach
from calib.ik._solve import IKResult, solve
from calib.ik.errors import ConfigurationFlipError, UnreachableTargetError

__all__ = [
    "CONFIGURATION_NAMES",
    "ConfigurationFlipError",
    "IKResult",
    "UnreachableTargetError",
    "arm_configuration",
    "outside_reach",
    "solve",
]
