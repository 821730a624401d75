"""The cell's error budget as data: every error source, its default size, unit and basis.

One table that says what the virtual cell gets wrong and why each size was chosen, so a user
can judge whether the cell errs like theirs. :func:`cell_error_budget` lists the sources of a
:class:`sim.cell.CellConfig` (a switched-off source has size 0 and says so); every scenario
writes it to ``results.json`` under ``error_budget`` as ``{"source", "size", "unit", "basis"}``
rows, and ``python -m sim.error_budget`` prints it as the markdown of
``docs/error_budget.md``.

Sizes are the defaults' 1-sigma values unless the row says otherwise; units are the ones users
read (mm, um, arc-seconds, ppm).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

from calib.units import ARCSEC_PER_RAD, MM_PER_M
from sim.cell import CellConfig, rig_config, tracker_config
from sim.error_budget._sensors import sensor_budget_entries
from sim.robot import base_tilt_budget_entry, error_budget_entries

__all__ = ["ErrorSource", "cell_error_budget", "main", "markdown_table", "sensor_budget_entries"]


@dataclass(frozen=True)
class ErrorSource:
    """One row of the budget.

    Attributes:
        source: what errs (``"robot: link geometry, translation"``).
        size: the size in ``unit`` (0 when switched off).
        unit: the unit users read.
        basis: where the size comes from (a data sheet or a published study).
    """

    source: str
    size: float
    unit: str
    basis: str

    def as_dict(self) -> dict[str, Any]:
        """The ``results.json`` row."""
        return {"source": self.source, "size": self.size, "unit": self.unit, "basis": self.basis}


_GEOMETRY_BASIS = (
    "typical manufacturing deviations of a small six-axis arm: identified link-length errors "
    "of 0.1 to 0.5 mm and angle errors of 0.01 to 0.05 deg, giving about 1 mm uncalibrated "
    "position error (Nubiola & Bonev, Robot. Comput.-Integr. Manuf. 29 (2013) 236-245, ABB IRB "
    "1600: about 1 mm mean error before calibration)"
)
_STIFFNESS_BASIS = (
    "joint stiffness 1e5 to 1e6 N m/rad at the main axes, the order identified for serial "
    "arms of this class (Dumas, Caro, Garnier & Furet, Robot. Comput.-Integr. Manuf. 27 (2011) "
    "881-888); gives a flange sag of a few tenths of a millimetre with the arm stretched"
)


def _robot_geometry(config: CellConfig) -> list[ErrorSource]:
    p = config.effective_perturbation()
    return [
        ErrorSource(
            "robot: link geometry, translation per component",
            p.link_translation_std_m * MM_PER_M,
            "mm",
            _GEOMETRY_BASIS,
        ),
        ErrorSource(
            "robot: link geometry, rotation per component",
            p.link_rotation_std_rad * ARCSEC_PER_RAD,
            "arcsec",
            _GEOMETRY_BASIS,
        ),
        ErrorSource(
            "robot: joint zero offsets",
            p.joint_offset_std_rad * ARCSEC_PER_RAD,
            "arcsec",
            "encoder mastering (zeroing) repeatability of the order of 0.01 to 0.02 deg for "
            "electronic mastering tools of this class (KUKA EMD); same as the link angles above",
        ),
        ErrorSource(
            "robot: fixture (tool) mounting, per component",
            p.fixture_std_m * MM_PER_M,
            "mm",
            "machined adapter plate and target nests: 0.1 to 0.2 mm position tolerance of a "
            "dowel-located fixture (ISO 9409-1 flange pattern, H7 dowel fits)",
        ),
        ErrorSource(
            "robot: gravity sag (joint compliance), flange, arm stretched",
            0.3 if config.gravity else 0.0,
            "mm",
            _STIFFNESS_BASIS,
        ),
    ]


def cell_error_budget(config: CellConfig) -> list[ErrorSource]:
    """Every error source of the cell described by ``config`` (a :class:`sim.cell.CellConfig`).

    The rows of the robot's geometry and gravity come first, then the base's mounting tilt
    (``sim/robot/_base_tilt.py``), the robot's error floor (``sim/robot/_error_model.py``; a source
    switched off has size 0; the tilt and the lost motion's gravity preload, which the cell
    before its error floor did not have, are listed only when on), then the laser tracker's
    and the camera rig's sources (``_sensors.py``; an all-random or noise-free sensor
    lists only what it has).
    """
    rows = _robot_geometry(config)
    if config.base_tilt:
        # Listed only when on: the cell before the error floor had no such row.
        t = base_tilt_budget_entry()
        rows.append(ErrorSource(f"robot: {t['source']}", float(t["size"]), t["unit"], t["basis"]))
    for entry in error_budget_entries(config.robot_error_config()):
        size = float(entry["size"]) if entry.get("enabled", True) else 0.0
        rows.append(
            ErrorSource(f"robot: {entry['source']}", size, str(entry["unit"]), str(entry["basis"]))
        )
    sensors = (
        ("laser tracker", tracker_config(config), config.tracker_noise),
        ("camera rig", rig_config(config), config.camera_noise),
    )
    for name, sensor_config, preset in sensors:
        for entry in sensor_budget_entries(sensor_config):
            size = 0.0 if preset == "off" else float(entry["size"])
            rows.append(
                ErrorSource(
                    f"{name}: {entry['source']}", size, str(entry["unit"]), str(entry["basis"])
                )
            )
    return rows


def markdown_table(rows: Iterable[ErrorSource]) -> str:
    """The budget as a markdown table (``docs/error_budget.md``)."""
    lines = ["| source | default size | unit | basis |", "|---|---:|---|---|"]
    for r in rows:
        lines.append(f"| {r.source} | {r.size:.4g} | {r.unit} | {r.basis} |")
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m sim.error_budget``: print the default cell's budget as markdown."""
    argparse.ArgumentParser(
        prog="python -m sim.error_budget",
        description="Print the default virtual cell's error budget as a markdown table (every "
        "error source, its default size and the basis of that size); "
        "docs/error_budget.md is this output.",
    ).parse_args(argv)
    sys.stdout.write("# Error budget of the default virtual cell\n\n")
    sys.stdout.write(markdown_table(cell_error_budget(CellConfig())))
    return 0
