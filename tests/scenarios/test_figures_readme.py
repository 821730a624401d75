"""``python -m scenarios.figures`` never passes a ``--quick`` benchmark off as the real one."""

from __future__ import annotations

import json

import pytest

from scenarios.figures.cli import main
from scenarios.figures.readme import QUICK_WARNING, readme_section

MACHINE = {
    "cpu_model": "Test CPU",
    "logical_cores": 2,
    "usable_cores": 2,
    "memory_gb": 1.0,
    "python": "3",
    "versions": {"numpy": "x"},
}


def _bench(quick: bool) -> dict:
    return {"machine": MACHINE, "quick": quick, "sections": {}, "errors": {}}


def test_section_marks_a_quick_benchmark_and_only_a_quick_one():
    quick = readme_section(_bench(True), None, None, measured_on="2026-12-17")
    full = readme_section(_bench(False), None, None, measured_on="2026-12-17")
    assert QUICK_WARNING in quick and "QUICK BENCHMARK" in quick
    assert "scenarios.benchmarks --quick`" in quick
    assert QUICK_WARNING not in full and "QUICK" not in full and "--quick`" not in full
    assert "on 2026-12-17 on Test CPU" in full


def _run_cli(tmp_path, quick: bool, *extra: str) -> int:
    bench = tmp_path / "benchmark.json"
    bench.write_text(json.dumps(_bench(quick)))
    return main(
        [
            "--only",
            "readme",
            "--out",
            str(tmp_path / "docs"),
            "--benchmark",
            str(bench),
            "--mc",
            str(tmp_path / "no_cal"),
            "--registration-mc",
            str(tmp_path / "no_reg"),
            *extra,
        ]
    )


def test_cli_refuses_a_quick_benchmark(tmp_path):
    with pytest.raises(SystemExit) as exc:
        _run_cli(tmp_path, True)
    assert "--quick" in str(exc.value) and "--allow-quick-benchmark" in str(exc.value)
    assert not (tmp_path / "docs" / "README_section.md").exists()


def test_cli_marks_an_allowed_quick_benchmark_in_the_output_and_the_section(tmp_path, capsys):
    assert _run_cli(tmp_path, True, "--allow-quick-benchmark") == 0
    assert QUICK_WARNING in capsys.readouterr().err
    assert QUICK_WARNING in (tmp_path / "docs" / "README_section.md").read_text()


def test_cli_writes_a_full_benchmark_without_a_warning(tmp_path, capsys):
    assert _run_cli(tmp_path, False) == 0
    assert "warning" not in capsys.readouterr().err
    text = (tmp_path / "docs" / "README_section.md").read_text()
    assert QUICK_WARNING not in text and "(UTC) on Test CPU" in text
