"""The command line's errors: bad input (exit status 2) and a failed run (exit status 1)."""

from __future__ import annotations

from calib.errors import CalibError


class InputError(CalibError, ValueError):
    """Bad input to the command line (exit status 2); the message names the file or flag."""


class RunError(CalibError):
    """The run failed on valid input (exit status 1)."""
