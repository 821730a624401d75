"""``python -m scenarios.regional_accuracy``: regional accuracy (:mod:`scenarios.regional`).

This module keeps the command and the names users imported from it before the scenario became a
package. Run as a command it parses the arguments before anything else is imported, so
``--help`` stays fast; imported, it imports the names from their modules.
"""

from __future__ import annotations

from scenarios.regional.__main__ import main

if __name__ == "__main__":
    raise SystemExit(main())

# Imported, not run: the names users imported from this module (the pipeline, mujoco, rerun).
from scenarios.pipeline.calibration import IDENTIFIERS, SIMULTANEOUS, Calibrated, regauge_base
from scenarios.regional import SCENARIO
from scenarios.regional.cli import build_parser, config_from_args
from scenarios.regional.config import ALL_METHODS, AXIS_METHOD, PAPER, PRIMARY, RegionalConfig
from scenarios.regional.data import RegionalRun
from scenarios.regional.run import run
from scenarios.regional.science import compute

__all__ = [
    "ALL_METHODS",
    "AXIS_METHOD",
    "IDENTIFIERS",
    "PAPER",
    "PRIMARY",
    "SCENARIO",
    "SIMULTANEOUS",
    "Calibrated",
    "RegionalConfig",
    "RegionalRun",
    "build_parser",
    "compute",
    "config_from_args",
    "main",
    "regauge_base",
    "run",
]
