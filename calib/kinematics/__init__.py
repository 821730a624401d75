"""Forward kinematics of a D-H serial arm: :class:`KinematicModel` and its Jacobians.

The one public import path of the package's names: the model (``_model.py``), the joint and
parameter Jacobians from the D-H frames (``_jacobians.py``) and the errors (``errors.py``).
"""

from calib.kinematics._jacobians import joint_jacobian_from_frames, parameter_jacobian_from_frames
from calib.kinematics._model import BASE_PARAMETER_NAMES, LINK_PARAMETER_KINDS, KinematicModel
from calib.kinematics.errors import JointLimitError

__all__ = [
    "BASE_PARAMETER_NAMES",
    "LINK_PARAMETER_KINDS",
    "JointLimitError",
    "KinematicModel",
    "joint_jacobian_from_frames",
    "parameter_jacobian_from_frames",
]
