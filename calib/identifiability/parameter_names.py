"""The names of the identification parameters: D-H rows, base frame, target offset.

A model's link and base parameters are :attr:`calib.kinematics.KinematicModel.parameter_names`;
the target offset on the flange adds ``tx, ty, tz``. Angles (``theta``, ``alpha``, ``beta``,
``base_r*``) are in rad, lengths in m. All names are public in :mod:`calib.identifiability`.
"""

from __future__ import annotations

from calib.kinematics import BASE_PARAMETER_NAMES, KinematicModel

__all__ = [
    "OFFSET_PARAMETER_NAMES",
    "candidate_parameters",
    "full_parameter_names",
    "is_angle",
    "paper_parameters",
]

#: Names of the three target-offset parameters (the point on the flange, flange frame, m).
OFFSET_PARAMETER_NAMES: tuple[str, ...] = ("tx", "ty", "tz")


_ANGLE_KINDS = ("theta", "alpha", "beta", "base_r")


def full_parameter_names(model: KinematicModel) -> tuple[str, ...]:
    """All ``5 n + 9`` parameters: :attr:`KinematicModel.parameter_names` then ``tx, ty, tz``."""
    return tuple(model.parameter_names) + OFFSET_PARAMETER_NAMES


def is_angle(name: str) -> bool:
    """Whether a parameter name is an angle (rad) rather than a length (m)."""
    return name.startswith(_ANGLE_KINDS)


def paper_parameters(model: KinematicModel) -> tuple[str, ...]:
    """The paper's 27 parameters: ``theta_i, alpha_i, a_i, d_i`` per link, then ``tx, ty, tz``.

    Same order as the columns of Liu et al. (2016), eq. (20). The base frame is held fixed.
    """
    names = []
    for i in range(model.n_joints):
        names += [f"theta{i + 1}", f"alpha{i + 1}", f"a{i + 1}", f"d{i + 1}"]
    return (*names, *OFFSET_PARAMETER_NAMES)


def candidate_parameters(model: KinematicModel, *, estimate_base: bool = False) -> tuple[str, ...]:
    """Candidate set before reduction: each row's ``theta, d|beta, a, alpha``, base, offset.

    Hayati rows (``model.hayati[i]``) contribute ``beta_i`` instead of ``d_i``.
    """
    names = list(model.row_parameter_names)
    if estimate_base:
        names += list(BASE_PARAMETER_NAMES)
    return (*names, *OFFSET_PARAMETER_NAMES)
