"""The virtual camera rig: the rig, its layouts, its specification, its error models.

:class:`CameraRig` (``_rig.py``: cameras, scene, render, ``visibility``, ``measure``); the
layouts :data:`RIG_LAYOUTS` and the rig's station :func:`default_rig_pose` (``_layouts.py``,
numpy only); :class:`CameraRigConfig` and the centroid :data:`NOISE_PRESETS` (``_config.py``);
the rig's own calibration error (``_config.py``: :class:`RigCalibrationErrorModel`, its sizes;
``_calibration.py``: its draw and covariance); the non-rigid systematic errors
(``_error_model.py``: :class:`CameraErrorModel`, the drawn :class:`RigErrorState`); which
cameras see a target (``_visibility.py``); imaging, triangulation and covariance of one target
(``_measure.py``); the rig's systematic error split into its rigid common mode and the rest
(``_common_mode.py``).

This module is the one public path of these names. It loads each part on first use (PEP 562),
so that a command line's ``--help`` can list :data:`RIG_LAYOUTS` without loading MuJoCo.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from sim.camera._calibration import calibration_covariance, draw_calibration, scaled_cameras
    from sim.camera._common_mode import RIG_PRIOR_DRAWS, RIG_PRIOR_SEED, rig_common_mode
    from sim.camera._config import NOISE_PRESETS, CameraRigConfig, RigCalibrationErrorModel
    from sim.camera._error_model import (
        CameraErrorModel,
        RigErrorState,
        incidence_geometry,
        nonrigid_covariance,
        projection_jacobian,
    )
    from sim.camera._layouts import (
        DEFAULT_LAYOUT,
        DEFAULT_WORKING_VOLUME,
        LEGACY_LAYOUT,
        RIG_LAYOUTS,
        TOOL_FACING,
        RigLayout,
        default_rig_pose,
    )
    from sim.camera._measure import exact_points, measure_target, true_pixels
    from sim.camera._rig import CameraRig
    from sim.camera._visibility import camera_visibility, incidence_angles_deg

#: Each public name and the private module that defines it.
_HOMES: dict[str, str] = {
    "calibration_covariance": "_calibration",
    "draw_calibration": "_calibration",
    "scaled_cameras": "_calibration",
    "RIG_PRIOR_DRAWS": "_common_mode",
    "RIG_PRIOR_SEED": "_common_mode",
    "rig_common_mode": "_common_mode",
    "NOISE_PRESETS": "_config",
    "CameraRigConfig": "_config",
    "RigCalibrationErrorModel": "_config",
    "CameraErrorModel": "_error_model",
    "RigErrorState": "_error_model",
    "incidence_geometry": "_error_model",
    "nonrigid_covariance": "_error_model",
    "projection_jacobian": "_error_model",
    "DEFAULT_LAYOUT": "_layouts",
    "DEFAULT_WORKING_VOLUME": "_layouts",
    "LEGACY_LAYOUT": "_layouts",
    "RIG_LAYOUTS": "_layouts",
    "TOOL_FACING": "_layouts",
    "RigLayout": "_layouts",
    "default_rig_pose": "_layouts",
    "exact_points": "_measure",
    "measure_target": "_measure",
    "true_pixels": "_measure",
    "CameraRig": "_rig",
    "camera_visibility": "_visibility",
    "incidence_angles_deg": "_visibility",
}

__all__ = [
    "DEFAULT_LAYOUT",
    "DEFAULT_WORKING_VOLUME",
    "LEGACY_LAYOUT",
    "NOISE_PRESETS",
    "RIG_LAYOUTS",
    "RIG_PRIOR_DRAWS",
    "RIG_PRIOR_SEED",
    "TOOL_FACING",
    "CameraErrorModel",
    "CameraRig",
    "CameraRigConfig",
    "RigCalibrationErrorModel",
    "RigErrorState",
    "RigLayout",
    "calibration_covariance",
    "camera_visibility",
    "default_rig_pose",
    "draw_calibration",
    "exact_points",
    "incidence_angles_deg",
    "incidence_geometry",
    "measure_target",
    "nonrigid_covariance",
    "projection_jacobian",
    "rig_common_mode",
    "scaled_cameras",
    "true_pixels",
]


def __getattr__(name: str) -> Any:
    home = _HOMES.get(name)
    if home is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{home}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
