"""Calibration math for real data: transforms, registration, kinematics, IK, identification.

This package imports nothing of the rest of the project, nor mujoco or rerun: numpy and scipy only.

The names a user imports most are here (``from calib import register, KinematicModel``); each
also lives in its sub-package (``calib.registration``, ``calib.kinematics``, ...), the map is in
ARCHITECTURE.md. They are loaded on first use (PEP 562), so ``import calib`` stays light: the
command lines answer ``--help`` without numpy's and scipy's start-up.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from calib.errors import CalibError
    from calib.identifiability import analyse
    from calib.identification import Identification, IdentifyOptions, identify
    from calib.io.dataset import Dataset, load_csv
    from calib.io.points import load_points
    from calib.io.robot_table import load_table
    from calib.kinematics import KinematicModel
    from calib.registration import Registration, register, register_batch

#: The curated names and the module each comes from.
_EXPORTS: dict[str, str] = {
    "CalibError": "calib.errors",
    "Dataset": "calib.io.dataset",
    "Identification": "calib.identification",
    "IdentifyOptions": "calib.identification",
    "KinematicModel": "calib.kinematics",
    "Registration": "calib.registration",
    "analyse": "calib.identifiability",
    "identify": "calib.identification",
    "load_csv": "calib.io.dataset",
    "load_points": "calib.io.points",
    "load_table": "calib.io.robot_table",
    "register": "calib.registration",
    "register_batch": "calib.registration",
}

__all__ = [
    "CalibError",
    "Dataset",
    "Identification",
    "IdentifyOptions",
    "KinematicModel",
    "Registration",
    "analyse",
    "identify",
    "load_csv",
    "load_points",
    "load_table",
    "register",
    "register_batch",
]


def __getattr__(name: str) -> Any:
    """A curated name, imported from its module on first use."""
    try:
        module = _EXPORTS[name]
    except KeyError:
        raise AttributeError(f"module 'calib' has no attribute {name!r}") from None
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
