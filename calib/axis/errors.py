"""Method [19]'s errors (public in :mod:`calib.axis`)."""

from __future__ import annotations

from calib.errors import CalibError


class AxisRegistrationError(CalibError, ValueError):
    """The sweeps cannot define the base frame (too few points, collinear, parallel axes...)."""

    __module__ = "calib.axis"  # its public home, in tracebacks and pickles
