"""The identifiability analysis' errors (public in :mod:`calib.identifiability`)."""

from __future__ import annotations

from calib.errors import CalibError


class IdentifiabilityError(CalibError, ValueError):
    """Bad input to the identifiability analysis (unknown parameter names, shapes, tolerances)."""

    __module__ = "calib.identifiability"  # its public home, in tracebacks and pickles
