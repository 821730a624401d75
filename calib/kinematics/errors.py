"""The kinematic model's errors (public in :mod:`calib.kinematics`)."""

from __future__ import annotations

from calib.errors import CalibError


class JointLimitError(CalibError, ValueError):
    """Joint angles lie outside the model's joint limits where limits are enforced."""

    __module__ = "calib.kinematics"  # its public home, in tracebacks and pickles
