"""The ISO 9283 pose accuracy and repeatability test of the virtual arm."""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

import numpy as np
from numpy.typing import NDArray

from calib import iso9283
from calib import transforms as tf
from calib.units import MM, MM_PER_M
from scenarios import harness
from scenarios.errors import ScenarioInputError
from scenarios.pipeline.cube_plan import plan_cube, tool_orientation
from scenarios.report import Report, Table
from sim.cell import Cell, CellConfig, build_cell
from sim.error_budget import cell_error_budget

__all__ = ["DATASHEET_RP_MM", "SCENARIO", "IsoConfig", "IsoRun", "run"]

Array = NDArray[np.float64]

SCENARIO = "iso9283"
#: KUKA KR 5 arc data sheet: pose repeatability (ISO 9283) +-0.04 mm.
DATASHEET_RP_MM = 0.04
#: The test cube: centre and edge in the base frame (the paper's region O of the calibration,
#: the portion of the workspace with the greatest use, as the standard asks), m.
ISO_CUBE_CENTRE_MM: tuple[float, float, float] = (850.0, 0.0, 900.0)
ISO_CUBE_EDGE_MM = 300.0


@dataclass(frozen=True)
class IsoConfig:
    """Everything a run of the test depends on.

    Attributes:
        seed: the run's seed.
        cell: the virtual cell.
        cycles: cycles through P1 .. P5 (the standard: 30).
        repeats: tracker readings per visit, averaged.
        centre_mm: the test cube's centre, base frame, mm.
        edge_mm: the test cube's edge, mm.
        out_dir: output folder; json_path, recording, recording_path, quiet as the other
            scenarios (this test writes no recording).
    """

    seed: int = 0
    cell: CellConfig = field(default_factory=CellConfig)
    cycles: int = iso9283.ISO_CYCLES
    repeats: int = 20
    centre_mm: tuple[float, float, float] = ISO_CUBE_CENTRE_MM
    edge_mm: float = ISO_CUBE_EDGE_MM
    out_dir: Path = Path("out") / SCENARIO
    json_path: str | None = None
    recording: bool = False
    recording_path: Path | None = None
    quiet: bool = False

    def __post_init__(self) -> None:
        for name in ("seed", "cycles", "repeats"):
            v = getattr(self, name)
            if int(v) != v or v < (0 if name == "seed" else 1):
                raise ScenarioInputError(
                    f"{name} must be a whole number >= 1 (seed >= 0), got {v!r}"
                )
        if self.cycles < 2:
            raise ScenarioInputError(f"cycles must be >= 2 (a repeatability), got {self.cycles}")
        if not (np.isfinite(self.edge_mm) and 0 < self.edge_mm <= 1000):
            raise ScenarioInputError(f"edge_mm must be in (0, 1000] mm, got {self.edge_mm!r}")


@dataclass
class IsoRun:
    """What :func:`run` returns: the characteristics (SI) and what was written."""

    characteristics: iso9283.PoseCharacteristics
    commanded_base: Array
    attained_base: Array
    results: dict[str, Any]
    report: Report
    files: dict[str, Path]


def measure_cycles(cell: Cell, q_points: Array, cycles: int, repeats: int) -> Array:
    """``(cycles, 5, 3)`` the tracker's measurements of each visit, carried into the base frame.

    Every cycle is one visit of each point in the order P1 .. P5 (:meth:`sim.cell.Cell.visit`).
    """
    T_base_tracker = cell.T_base(cell.tracker)
    out = np.empty((cycles, q_points.shape[0], 3))
    for c in range(cycles):
        cell.visit(q_points)
        m = cell.measure_tracker(q_points, repeats=repeats)
        m.require_all_valid()
        out[c] = tf.apply(T_base_tracker, m.points)
    return out


def run(config: IsoConfig | None = None, *, stream: TextIO | None = None) -> IsoRun:
    """Run the test (module docstring) and write ``results.json`` and ``report.md``.

    Raises:
        scenarios.io.OutputFolderError: an output path cannot be written.
        scenarios.pipeline.cube_plan.UnreachableCubeError: a test point is out of reach.
        sim.measurement.MissingMeasurementError: the tracker cannot see a test point.
    """
    config = IsoConfig() if config is None else config
    stream = sys.stdout if stream is None else stream
    t0 = time.perf_counter()
    out = harness.prepare_for(config, SCENARIO)
    with harness.discard_on_failure(out):
        cell = build_cell(config.cell, config.seed)
        points = iso9283.cube_test_points(np.asarray(config.centre_mm) * MM, config.edge_mm * MM)
        orientation = tool_orientation(cell, points, sensors=(cell.tracker,))
        q = plan_cube(cell, points, orientation).q
        attained = measure_cycles(cell, q, config.cycles, config.repeats)
        chars = iso9283.evaluate(attained, points)
        results = build_results(config, chars, points)
        results["error_budget"] = [row.as_dict() for row in cell_error_budget(config.cell)]
        report = build_report(config, results)
        total = time.perf_counter() - t0
        files = harness.finish(
            out,
            results,
            report,
            {},
            {"total_s": total},
            json_path=config.json_path,
            quiet=config.quiet,
            stream=stream,
            total_s=total,
        )
        return IsoRun(chars, points, attained, results, report, files)


def build_results(
    config: IsoConfig, chars: iso9283.PoseCharacteristics, points: Array
) -> dict[str, Any]:
    """``results.json``: ``points.<P>.ap_mm`` / ``rp_mm``, and ``ap_mm`` / ``rp_mm`` the worst."""
    per = {
        name: {
            "commanded_mm": (points[k] * MM_PER_M).tolist(),
            "ap_mm": float(chars.ap_m[k] * MM_PER_M),
            "ap_xyz_mm": (chars.ap_xyz_m[k] * MM_PER_M).tolist(),
            "rp_mm": float(chars.rp_m[k] * MM_PER_M),
        }
        for k, name in enumerate(chars.names)
    }
    rp = float(np.max(chars.rp_m) * MM_PER_M)
    return {
        "scenario": SCENARIO,
        "seed": int(config.seed),
        "config": {
            "cycles": int(config.cycles),
            "repeats": int(config.repeats),
            "centre_mm": list(config.centre_mm),
            "edge_mm": float(config.edge_mm),
            "cell": config.cell.summary(),
        },
        "points": per,
        "ap_mm": float(np.max(chars.ap_m) * MM_PER_M),
        "rp_mm": rp,
        "datasheet_rp_mm": DATASHEET_RP_MM,
        "rp_vs_datasheet": rp / DATASHEET_RP_MM,
        "warnings": list(chars.warnings),
    }


def build_report(config: IsoConfig, results: dict[str, Any]) -> Report:
    """The printed report: AP and RP per point beside the data sheet."""
    report = Report("ISO 9283 pose accuracy and repeatability of the virtual KR 5 arc")
    table = Table(
        f"{config.cycles} cycles P1 -> P5, tracker readings carried into the true base frame",
        ["point", "AP / mm", "APx / mm", "APy / mm", "APz / mm", "RP / mm"],
        formats={1: ".4f", 2: ".4f", 3: ".4f", 4: ".4f", 5: ".4f"},
    )
    for name, p in results["points"].items():
        table.add_row(name, p["ap_mm"], *p["ap_xyz_mm"], p["rp_mm"])
    table.notes.append(
        f"RP (worst point) {results['rp_mm']:.4f} mm against the data sheet's "
        f"+-{DATASHEET_RP_MM} mm ({results['rp_vs_datasheet']:.2f} x). AP is the uncalibrated "
        "robot's accuracy: geometry, gravity sag and thermal drift, before any calibration."
    )
    for w in results["warnings"]:
        table.notes.append(f"warning: {w}")
    report.table(table)
    return report
