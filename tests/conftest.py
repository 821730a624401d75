"""Test-wide settings: Hypothesis runs derandomized, so a run is the same on every machine.

The property tests draw their examples from a fixed seed derived from each test (Hypothesis'
``derandomize``): CI gives the same verdict on the same code, as every other test here does.
To explore new examples (a fuzzing session, not CI), set ``HYPOTHESIS_PROFILE=explore``.

A run that leaves a file or folder in the checkout (outside the tools' own caches) fails: tests
write into ``tmp_path``, never beside the code.
"""

import os
import sys
from pathlib import Path

import pytest
from hypothesis import settings

settings.register_profile("default", derandomize=True)
settings.register_profile("explore", derandomize=False)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))


# --- The test run leaves nothing in the checkout -------------------------------------------
#: What a test run may leave beside the code: caches of the tools themselves.
_TOOL_CACHES = {".pytest_cache", ".hypothesis", ".ruff_cache", "__pycache__"}
_REPO = Path(__file__).resolve().parents[1]


def _checkout_files() -> set[str]:
    """Every file and folder under the checkout, tools' caches and ``.git`` excluded."""
    found: set[str] = set()
    for root, dirs, files in os.walk(_REPO):
        dirs[:] = [
            d for d in dirs if d not in _TOOL_CACHES and d != ".git" and not d.endswith(".egg-info")
        ]
        rel = Path(root).relative_to(_REPO)
        found.update(str(rel / name) for name in (*dirs, *files))
    return found


def pytest_sessionstart(session: pytest.Session) -> None:
    session.config.stash[_BEFORE] = _checkout_files()


def pytest_sessionfinish(session: pytest.Session, exitstatus: int) -> None:
    before = session.config.stash.get(_BEFORE, None)
    if before is None:
        return
    left = sorted(_checkout_files() - before)
    if left:
        shown = ", ".join(left[:10]) + (f" and {len(left) - 10} more" if len(left) > 10 else "")
        print(f"\nERROR: the test run left files in the checkout: {shown}", file=sys.stderr)
        session.exitstatus = pytest.ExitCode.TESTS_FAILED


_BEFORE = pytest.StashKey[set[str]]()
