"""Every console session printed in the docs is what the code prints today.

The real-data guide (``docs/real_data.md``) and the README show commands with their output:
the generated example dataset, ``python -m calib identify`` and ``register`` on it, and the
refusals of bad input. Each ``$ command`` block is run here, in a scratch folder laid out like
the repository root (``docs`` linked in, outputs under ``out/``), and its output must equal the
published one word for word (line wrapping aside). The findings' seed-0 figures of the cube
scenario are checked against a run at the digits shown. A change that moves a published figure,
or a message, fails here until the docs are updated with it. (The figures of the 200- and
1000-cell studies are not rerun here: a study takes minutes to hours.)
"""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
DOCS = ("docs/real_data.md", "README.md")


def _sessions(text: str) -> list[tuple[str, str]]:
    """``(command, expected output)`` of every ``$ python ...`` line in fenced blocks."""
    sessions: list[tuple[str, str]] = []
    for block in re.findall(r"```[a-z]*\n(.*?)```", text, flags=re.S):
        lines = block.splitlines()
        if not lines or not lines[0].startswith("$ python"):
            continue
        i = 0
        while i < len(lines):
            command = lines[i][2:]
            while command.endswith("\\"):
                i += 1
                command = command[:-1] + " " + lines[i].strip()
            i += 1
            start = i
            while i < len(lines) and not lines[i].startswith("$ "):
                i += 1
            sessions.append((command, "\n".join(lines[start:i])))
    return sessions


def _published() -> list[tuple[str, str, str]]:
    out = []
    for doc in DOCS:
        for command, expected in _sessions((REPO / doc).read_text()):
            out.append((doc, command, expected))
    return out


SESSIONS = _published()


@pytest.fixture(scope="module")
def scratch(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A folder that looks like the repository root to the published commands."""
    root = tmp_path_factory.mktemp("published")
    (root / "docs").symlink_to(REPO / "docs")
    (root / "models").symlink_to(REPO / "models")
    return root


def _run(command: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    args = shlex.split(command)
    assert args[0] == "python"
    env = {**os.environ, "PYTHONPATH": str(REPO), "COLUMNS": "100"}
    return subprocess.run(
        [sys.executable, *args[1:]],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )


def _words(text: str) -> list[str]:
    return text.split()


def test_the_docs_publish_console_sessions() -> None:
    commands = [c for _, c, _ in SESSIONS]
    assert any("make_tracker_dataset.py" in c for c in commands)
    assert any(c.startswith("python -m calib identify") for c in commands)
    assert any(c.startswith("python -m calib register") for c in commands)


@pytest.mark.parametrize(
    ("doc", "command", "expected"),
    SESSIONS,
    ids=[f"{d}:{c[:60]}" for d, c, _ in SESSIONS],
)
def test_a_published_session_prints_what_the_code_prints(
    scratch: Path, doc: str, command: str, expected: str
) -> None:
    if "make_tracker_dataset.py" not in command:
        # the other sessions read the example dataset: make it once, as the guide does
        data = scratch / "out" / "real_data_example" / "data.csv"
        if not data.exists():
            made = _run(
                "python docs/examples/make_tracker_dataset.py out/real_data_example", scratch
            )
            assert made.returncode == 0, made.stderr
    proc = _run(command, scratch)
    printed = proc.stdout + proc.stderr
    assert _words(printed) == _words(expected), (
        f"{doc}: `{command}` now prints\n{printed}\ninstead of\n{expected}"
    )


def _shown(value_mm: float, text: str) -> str:
    """``value_mm`` rounded to as many decimals as the published ``text`` has."""
    return f"{value_mm:.{len(text.partition('.')[2])}f}"


def test_the_findings_seed_0_station_transfer_figures_are_what_the_cube_scenario_computes(
    tmp_path: Path,
) -> None:
    from scenarios.cube_registration import CubeConfig, run

    row = next(
        line
        for line in (REPO / "docs" / "findings.md").read_text().splitlines()
        if line.startswith("| Table 4: station transfer")
    )
    cell = re.search(
        r"(\d\.\d+) to (\d\.\d+), characteristic line (\d\.\d+) \(seed 0.*?; "
        r"(\d\.\d+) to (\d\.\d+) on the paper's five points",
        row,
    )
    assert cell, row
    lo, hi, cl, paper_lo, paper_hi = cell.groups()
    results = run(
        CubeConfig(seed=0, out_dir=tmp_path / "cube", recording=False, quiet=True)
    ).results
    simulated = {
        m: v["rms_mm"] for m, v in results["station_transfer"]["simulated"]["methods"].items()
    }
    paper = {
        m: v["rms_mm"] for m, v in results["station_transfer"]["paper_data"]["methods"].items()
    }
    assert _shown(min(simulated.values()), lo) == lo
    assert _shown(max(simulated.values()), hi) == hi
    assert _shown(simulated["characteristic_line"], cl) == cl
    assert _shown(min(paper.values()), paper_lo) == paper_lo
    assert _shown(max(paper.values()), paper_hi) == paper_hi
