"""The scenarios' exceptions for bad input, on the project's one base ``CalibError``.

:class:`calib.errors.CalibError` is the base of every exception the project raises on purpose.

Each also derives from the built-in class the scenarios raised before (``ValueError``,
``TypeError``), so every handler that catches those keeps working; a command turns them into one
line on standard error and exit status 2 (:func:`scenarios.harness.scenario_main`).

The scenarios' other exceptions live beside the code that raises them, on the same base:
:class:`~scenarios.pipeline.cube_plan.UnreachableCubeError`,
:class:`~scenarios.io.OutputFolderError`,
:class:`~scenarios.monte_carlo.runner.ConfigMismatchError`,
:class:`~scenarios.monte_carlo.dask_backend.BackendUnavailableError` and
:class:`~scenarios.monte_carlo.backends.TrialFailedError`.
"""

from __future__ import annotations

from calib.errors import CalibError

__all__ = ["ScenarioInputError", "ScenarioTypeError", "TooFewPointsError"]


class ScenarioInputError(CalibError, ValueError):
    """An argument, option or configuration field of a scenario, study or benchmark is bad.

    The message names the input and what it must be.
    """


class ScenarioTypeError(CalibError, TypeError):
    """An object of a type the scenarios cannot handle (e.g. one to be written as JSON)."""


class TooFewPointsError(CalibError, ValueError):
    """A run cannot go on: too few of the planned poses or points were seen or feasible.

    The sensor saw too few of a plan's poses or points, or too few feasible poses could be
    drawn. The message says how many, why, and what to change (the sensor's station, the tool
    orientation, the sweep span). A Monte Carlo trial records it as a failed trial with this
    class's name.
    """
