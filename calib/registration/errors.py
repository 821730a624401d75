"""The registration's errors (public in :mod:`calib.registration`)."""

from __future__ import annotations

from calib.errors import CalibError


class DegenerateGeometryError(CalibError, ValueError):
    """The point geometry cannot determine the rigid transform (collinear, coincident, ...)."""

    __module__ = "calib.registration"  # its public home, in tracebacks and pickles
