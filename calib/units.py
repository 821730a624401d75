"""The one home of unit factors: SI inside the code, these factors at the edges users read.

Multiply an SI value by a ``*_PER_*`` factor to get the unit users read, divide to come back:
``rms_m * MM_PER_M`` is millimetres, ``angle_rad * ARCSEC_PER_RAD`` arc-seconds. The helpers
``to_mm``, ``to_um``, ``to_deg``, ``to_arcsec``, ``to_urad`` and ``to_ppm`` do the same for floats
and numpy arrays; ``to_rad`` takes degrees a user wrote back to radians.
"""

from __future__ import annotations

import math
from typing import TypeVar

import numpy as np

__all__ = [
    "ARCSEC",
    "ARCSEC_PER_DEG",
    "ARCSEC_PER_RAD",
    "DEG_PER_RAD",
    "MDEG_PER_DEG",
    "MM",
    "MM2",
    "MM2_PER_M2",
    "MM_PER_M",
    "MS_PER_S",
    "NS_PER_MS",
    "NS_PER_US",
    "PPM",
    "PPM_PER_ONE",
    "RAD_PER_DEG",
    "UDEG_PER_DEG",
    "UM",
    "UM_PER_M",
    "URAD",
    "URAD_PER_RAD",
    "US_PER_MS",
    "US_PER_S",
    "to_arcsec",
    "to_deg",
    "to_mm",
    "to_ppm",
    "to_rad",
    "to_um",
    "to_urad",
]

#: Millimetres per metre.
MM_PER_M = 1e3
#: Micrometres per metre.
UM_PER_M = 1e6
#: Square millimetres per square metre (covariances).
MM2_PER_M2 = 1e6
#: Degrees per radian.
DEG_PER_RAD = 180.0 / math.pi
#: Arc-seconds per radian (206264.8...).
ARCSEC_PER_RAD = 180.0 / math.pi * 3600.0
#: Radians per degree (for angles users write in degrees).
RAD_PER_DEG = math.pi / 180.0
#: Arc-seconds per degree.
ARCSEC_PER_DEG = 3600.0
#: Millidegrees per degree.
MDEG_PER_DEG = 1e3
#: Microdegrees per degree.
UDEG_PER_DEG = 1e6
#: Microradians per radian.
URAD_PER_RAD = 1e6
#: Parts per million per unit fraction (a scale error or expansion coefficient in ppm).
PPM_PER_ONE = 1e6
#: Milliseconds per second.
MS_PER_S = 1e3
#: Microseconds per second.
US_PER_S = 1e6
#: Microseconds per millisecond.
US_PER_MS = 1e3
#: Nanoseconds per microsecond.
NS_PER_US = 1e3
#: Nanoseconds per millisecond.
NS_PER_MS = 1e6

#: One millimetre in metres.
MM = 1e-3
#: One micrometre in metres.
UM = 1e-6
#: One square millimetre in square metres (covariances users write in mm^2).
MM2 = 1e-6
#: One arc-second in radians.
ARCSEC = math.pi / (180.0 * 3600.0)
#: One microradian in radians.
URAD = 1e-6
#: One part per million, as a fraction.
PPM = 1e-6

_Value = TypeVar("_Value", float, np.ndarray)


def to_mm(value_m: _Value) -> _Value:
    """Metres to millimetres."""
    return value_m * MM_PER_M


def to_um(value_m: _Value) -> _Value:
    """Metres to micrometres."""
    return value_m * UM_PER_M


def to_deg(value_rad: _Value) -> _Value:
    """Radians to degrees."""
    return value_rad * DEG_PER_RAD


def to_arcsec(value_rad: _Value) -> _Value:
    """Radians to arc-seconds."""
    return value_rad * ARCSEC_PER_RAD


def to_rad(value_deg: _Value) -> _Value:
    """Degrees to radians (bitwise what ``np.radians`` gives)."""
    return value_deg * RAD_PER_DEG


def to_urad(value_rad: _Value) -> _Value:
    """Radians to microradians."""
    return value_rad * URAD_PER_RAD


def to_ppm(value: _Value) -> _Value:
    """A fraction (scale error, expansion per kelvin) to parts per million."""
    return value * PPM_PER_ONE
