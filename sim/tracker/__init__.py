"""The virtual laser tracker: the instrument, its specification, its readings and error model.

:class:`LaserTracker` (``_tracker.py``: scene bodies, station checks, visibility, ``measure``);
:class:`TrackerConfig` with the data sheet's MPE figures and the cell's stations
:func:`default_tracker_pose`, :func:`second_station_pose` (``_config.py``); the readings
pipeline and the per-reading covariance (``_readings.py``: :func:`readings`, :func:`sigmas`,
:func:`random_covariance`); the per-station systematic error model (``_error_model.py``:
:class:`TrackerErrorModel`, its 14 parameters, their Jacobian, covariance and common-mode
split).

This module is the one public path of these names.
"""

from sim.tracker._config import TrackerConfig, default_tracker_pose, second_station_pose
from sim.tracker._error_model import (
    PARAMETER_NAMES,
    TrackerErrorModel,
    common_mode_split,
    draw_parameters,
    parameter_std,
    spherical,
    spherical_offsets,
    systematic_covariance,
    systematic_jacobian,
)
from sim.tracker._readings import random_covariance, readings, sigmas
from sim.tracker._tracker import LaserTracker

__all__ = [
    "PARAMETER_NAMES",
    "LaserTracker",
    "TrackerConfig",
    "TrackerErrorModel",
    "common_mode_split",
    "default_tracker_pose",
    "draw_parameters",
    "parameter_std",
    "random_covariance",
    "readings",
    "second_station_pose",
    "sigmas",
    "spherical",
    "spherical_offsets",
    "systematic_covariance",
    "systematic_jacobian",
]
