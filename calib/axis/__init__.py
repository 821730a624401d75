"""Method [19]: the robot base frame from circles swept by single joints.

The one public import path of the package's names: the sweeps, lines to a frame and
:func:`register_by_axis_rotation` (``_rotation.py``), the circle fit (``_circle_fit.py``), the
registration from axis directions read off the robot (``_readings.py``) and the errors
(``errors.py``).
"""

from calib.axis._circle_fit import CircleFit, fit_circle
from calib.axis._readings import register_by_axis_directions, rotation_from_directions
from calib.axis._rotation import (
    AxisRegistration,
    AxisSweep,
    axis_sweep,
    frame_from_lines,
    register_by_axis_rotation,
)
from calib.axis.errors import AxisRegistrationError

__all__ = [
    "AxisRegistration",
    "AxisRegistrationError",
    "AxisSweep",
    "CircleFit",
    "axis_sweep",
    "fit_circle",
    "frame_from_lines",
    "register_by_axis_directions",
    "register_by_axis_rotation",
    "rotation_from_directions",
]
