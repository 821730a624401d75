"""The scenarios' input errors are the project's errors and stay the built-in classes they were."""

from __future__ import annotations

import pytest

from calib.errors import CalibError
from scenarios.errors import ScenarioInputError, ScenarioTypeError


def test_scenario_errors_are_calib_errors_and_their_old_builtin_classes() -> None:
    assert issubclass(ScenarioInputError, CalibError) and issubclass(ScenarioInputError, ValueError)
    assert issubclass(ScenarioTypeError, CalibError) and issubclass(ScenarioTypeError, TypeError)


def test_a_bad_option_raises_the_input_error_a_value_error_handler_catches() -> None:
    from scenarios.monte_carlo.study import get_study

    with pytest.raises(ScenarioInputError, match="study must be one of"):
        get_study("nope")
    with pytest.raises(ValueError, match="study must be one of"):
        get_study("nope")


def test_too_few_points_is_a_project_error_and_still_a_value_error():
    from calib.errors import CalibError
    from scenarios.errors import TooFewPointsError

    assert issubclass(TooFewPointsError, CalibError)
    assert issubclass(TooFewPointsError, ValueError)


def test_no_plain_value_or_type_error_is_raised_in_scenarios_sim_or_models():
    import re
    from pathlib import Path

    repo = Path(__file__).resolve().parents[2]
    found = [
        f"{p.relative_to(repo)}:{n}"
        for floor in ("scenarios", "sim", "models")
        for p in sorted((repo / floor).rglob("*.py"))
        for n, line in enumerate(p.read_text().splitlines(), 1)
        if re.search(r"raise (ValueError|TypeError)\(", line)
    ]
    assert not found, found
