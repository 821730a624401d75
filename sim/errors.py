"""The simulator's exceptions, all on the project's one base :class:`calib.errors.CalibError`.

Each is also the built-in exception it replaced, so handlers that catch :class:`ValueError`
keep working.
"""

from __future__ import annotations

from calib.errors import CalibError

__all__ = ["MissingMeasurementError", "SimInputError"]


class SimInputError(CalibError, ValueError):
    """Bad input to the simulator: a configuration, a pose, a seed, a command.

    The message names what is wrong and what is expected.
    """


class MissingMeasurementError(CalibError, ValueError):
    """Raised when points are required but some were not measured; lists them and why."""
