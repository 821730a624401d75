"""The error budget: every source has a size and a basis, and docs/error_budget.md is current."""

from __future__ import annotations

import io
from contextlib import redirect_stdout
from pathlib import Path

import pytest

from sim import error_budget
from sim.cell import CellConfig

DOC = Path(__file__).resolve().parents[2] / "docs" / "error_budget.md"


def test_every_source_has_a_size_unit_and_basis() -> None:
    rows = error_budget.cell_error_budget(CellConfig())
    assert len(rows) > 30
    for r in rows:
        assert r.size >= 0 and r.unit and len(r.basis) > 10, r
    names = " ".join(r.source for r in rows)
    for needed in ("repeatability", "lost motion", "transmission", "thermal", "systematic"):
        assert needed in names


def test_switched_off_sources_have_size_zero() -> None:
    rows = error_budget.cell_error_budget(CellConfig.ideal())
    robot = [r for r in rows if r.source.startswith("robot:")]
    assert robot and all(r.size == 0 for r in robot)
    legacy = error_budget.cell_error_budget(CellConfig.legacy())
    floor = [r for r in legacy if "jitter" in r.source or "lost motion" in r.source]
    assert floor and all(r.size == 0 for r in floor)
    assert not any("systematic per station" in r.source for r in legacy)


def test_the_document_is_the_generated_table() -> None:
    out = io.StringIO()
    with redirect_stdout(out):
        error_budget.main([])
    assert DOC.read_text() == out.getvalue(), (
        "docs/error_budget.md is stale: python -m sim.error_budget > docs/error_budget.md"
    )


def test_base_tilt_row_is_listed_when_on_and_absent_before_the_error_floor() -> None:
    rows = {r.source: r for r in error_budget.cell_error_budget(CellConfig())}
    tilt = [r for name, r in rows.items() if "mounting tilt" in name]
    assert len(tilt) == 1 and 50 < tilt[0].size < 53  # 0.25 mrad in arc-seconds
    for cfg in (CellConfig.legacy(), CellConfig().with_(base_tilt=False)):
        assert not any("mounting tilt" in r.source for r in error_budget.cell_error_budget(cfg))
    preload = [r for name, r in rows.items() if "preload" in name]
    assert len(preload) == 1 and preload[0].size == 12.0


def test_help_describes_the_command_and_prints_no_table(capsys):
    with pytest.raises(SystemExit) as stop:
        error_budget.main(["--help"])
    assert stop.value.code == 0
    out = capsys.readouterr().out
    assert "usage: python -m sim.error_budget" in out and "|---|" not in out


@pytest.mark.parametrize(("switched", "kept"), [("tracker", "camera"), ("camera", "tracker")])
def test_a_sensor_with_noise_off_lists_no_error(switched, kept):
    on = error_budget.cell_error_budget(CellConfig())
    off = error_budget.cell_error_budget(CellConfig().with_(**{f"{switched}_noise": "off"}))
    prefix = {"tracker": "laser tracker:", "camera": "camera rig:"}

    def rows(budget, sensor):
        return [r for r in budget if r.source.startswith(prefix[sensor])]

    assert rows(on, switched) and all(r.size > 0 for r in rows(on, switched))
    assert all(r.size == 0.0 for r in rows(off, switched)), rows(off, switched)
    assert rows(off, kept) == rows(on, kept)  # the other sensor's rows are untouched
