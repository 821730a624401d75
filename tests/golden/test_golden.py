"""The science does not move under a refactoring.

Both scenarios' results for seeds 0 to 4 and the first five trials of each Monte Carlo study are
compared with the figures recorded by ``tests/golden/record.py`` before the restructuring, to a
relative 1e-9 (the characteristic line's arithmetic may be rewritten; anything else is exact in
practice). Keys added to the results since the recording are allowed; a recorded key that is
missing or whose value moved is a failure. Keys that describe the machine rather than the science
(``versions``, timing, file listings, paths; :data:`record.PROVENANCE_KEYS`) are kept in the files
for provenance and never compared, so a new release of a dependency fails here only if it moves a
figure; the message then names the figure, both values and the versions that produced each.
Re-record only for a change that is meant to change the science.
"""

from __future__ import annotations

import json
import math
from typing import Any

import pytest

from scenarios.io import versions
from tests.golden import record

REL = 1e-9
ABS = 1e-12

#: Dependencies whose new releases can move figures, and how (named in a failure's message).
SCIENCE_DEPENDENCIES = {
    "mujoco": "its statics and kinematics give the gravity sag and every true pose",
    "scipy": "its optimisers, Rotation and linear algebra give every fit",
    "numpy": "its linear algebra, random generators and summation order",
}


def _diff(expected: Any, actual: Any, path: str, out: list[str]) -> None:
    if isinstance(expected, dict):
        if not isinstance(actual, dict):
            out.append(f"{path}: expected a dict, got {type(actual).__name__}")
            return
        for key in sorted(set(expected) | set(actual)):
            if key in record.PROVENANCE_KEYS:
                continue  # the machine and the moment, not the science
            if key not in actual:
                out.append(f"{path}.{key}: missing")
            elif key not in expected:
                continue  # a key added to the schema is not a change of the science
            else:
                _diff(expected[key], actual[key], f"{path}.{key}", out)
    elif isinstance(expected, list):
        if not isinstance(actual, list) or len(actual) != len(expected):
            out.append(f"{path}: list length {len(expected)} -> {len(actual)}")
            return
        for i, (e, a) in enumerate(zip(expected, actual, strict=True)):
            _diff(e, a, f"{path}[{i}]", out)
    elif isinstance(expected, float) and isinstance(actual, int | float):
        if not math.isclose(expected, actual, rel_tol=REL, abs_tol=ABS):
            out.append(f"{path}: {expected!r} -> {actual!r}")
    elif expected != actual:
        out.append(f"{path}: {expected!r} -> {actual!r}")


def _versions_note(recorded: dict[str, str], now: dict[str, str]) -> str:
    """Both version sets, and which changed dependency could have moved a figure."""
    changed = [k for k in sorted(set(recorded) | set(now)) if recorded.get(k) != now.get(k)]
    lines = [
        "recorded with " + ", ".join(f"{k} {v}" for k, v in sorted(recorded.items())),
        "computed with " + ", ".join(f"{k} {v}" for k, v in sorted(now.items())),
    ]
    suspects = [
        f"{k} {recorded.get(k, '?')} -> {now.get(k, '?')} ({SCIENCE_DEPENDENCIES[k]})"
        for k in changed
        if k in SCIENCE_DEPENDENCIES
    ]
    if suspects:
        lines.append(
            "a dependency that can move the science changed: "
            + "; ".join(suspects)
            + ". If the code did not change, the new release moved these figures: pin the "
            "dependency or re-record (tests/golden/record.py) and say why in the commit."
        )
    else:
        lines.append("no dependency that can move the science changed: the code did")
    return "\n".join(lines)


def _compare(expected: Any, actual: Any) -> None:
    problems: list[str] = []
    _diff(expected, actual, "", problems)
    if problems:
        pytest.fail(
            f"{len(problems)} figures moved beyond rel {REL:g} (path: recorded -> now), first: "
            + "; ".join(problems[:10])
            + "\n"
            + _versions_note(record.recorded_versions(expected), versions()),
            pytrace=False,
        )


@pytest.mark.parametrize("seed", record.SEEDS)
@pytest.mark.parametrize("name", ["cube_registration", "regional_accuracy"])
def test_scenario_results_unchanged(name: str, seed: int) -> None:
    expected = json.loads(record.golden_path("scenario", name, seed).read_text())
    _compare(expected, record.scenario_results(name, seed))


@pytest.mark.parametrize("k", record.MC_TRIALS)
@pytest.mark.parametrize("study", ["registration", "calibration"])
def test_monte_carlo_trials_unchanged(study: str, k: int) -> None:
    expected = json.loads(record.golden_path("mc", study, k).read_text())
    _compare(expected, record.mc_trial(study, k))


def _first_float_path(obj: Any, path: tuple[Any, ...] = ()) -> tuple[Any, ...] | None:
    """The path to the first float figure in a results tree (provenance keys skipped)."""
    if isinstance(obj, dict):
        for key in sorted(obj):
            if key in record.PROVENANCE_KEYS:
                continue
            found = _first_float_path(obj[key], (*path, key))
            if found is not None:
                return found
    elif isinstance(obj, list):
        for i, value in enumerate(obj):
            found = _first_float_path(value, (*path, i))
            if found is not None:
                return found
    elif isinstance(obj, float) and obj != 0.0:
        return path
    return None


def _golden(kind: str, name: str, index: int) -> dict[str, Any]:
    return json.loads(record.golden_path(kind, name, index).read_text())


def test_the_comparison_sees_a_change() -> None:
    expected = _golden("scenario", "cube_registration", 0)
    changed = json.loads(json.dumps(expected))
    changed["seed"] = 99
    with pytest.raises(pytest.fail.Exception, match=r"\.seed: 0 -> 99"):
        _compare(expected, changed)


@pytest.mark.parametrize("kind,name", [("scenario", "regional_accuracy"), ("mc", "calibration")])
def test_a_moved_figure_fails_naming_it_and_the_versions(kind: str, name: str) -> None:
    expected = _golden(kind, name, 0)
    path = _first_float_path(expected)
    assert path is not None
    changed = json.loads(json.dumps(expected))
    node = changed
    for key in path[:-1]:
        node = node[key]
    old = node[path[-1]]
    node[path[-1]] = old * (1 + 1e-6)
    key = "".join(f"[{k}]" if isinstance(k, int) else f".{k}" for k in path)
    with pytest.raises(pytest.fail.Exception) as failure:
        _compare(expected, changed)
    message = str(failure.value)
    assert f"{key}: {old!r} -> {old * (1 + 1e-6)!r}" in message
    assert "recorded with" in message and "computed with" in message
    assert "mujoco " in message


def test_versions_and_machine_keys_are_never_compared() -> None:
    expected = _golden("scenario", "cube_registration", 0)
    changed = json.loads(json.dumps(expected))
    changed["versions"] = {"mujoco": "99.0.0", "numpy": "0.1"}
    changed["timing"] = {"total_s": 1.0}
    _compare(expected, changed)  # passes: provenance only
    del changed["versions"]
    _compare(expected, changed)


def test_a_changed_science_dependency_is_named() -> None:
    recorded = {"mujoco": "4.1.0", "scipy": "1.17.1", "python": "3.11.7"}
    now = {"mujoco": "4.2.0", "scipy": "1.17.1", "python": "3.12.0"}
    note = _versions_note(recorded, now)
    assert "mujoco 4.1.0 -> 4.2.0 (its statics" in note
    assert "scipy 1.17.1 ->" not in note
    assert "python" not in note.split("changed:")[1]
    assert "the code did" in _versions_note(recorded, {**recorded, "python": "3.12.0"})
