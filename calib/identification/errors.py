"""The identification's errors (public in :mod:`calib.identification`)."""

from __future__ import annotations

from calib.errors import CalibError


class IdentificationError(CalibError, ValueError):
    """The data cannot support the requested identification (too few poses, bad input)."""

    __module__ = "calib.identification"  # its public home, in tracebacks and pickles
