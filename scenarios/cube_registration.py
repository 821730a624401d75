"""``python -m scenarios.cube_registration``: the cube registration (:mod:`scenarios.cube`).

This module keeps the command and the names users imported from it before the scenario became a
package. Run as a command it parses the arguments before anything else is imported, so
``--help`` stays fast; imported, it imports the names from their modules.
"""

from __future__ import annotations

from scenarios.cube.__main__ import main

if __name__ == "__main__":
    raise SystemExit(main())

# Imported, not run: the names users imported from this module (the pipeline, mujoco, rerun).
from scenarios.cube import SCENARIO
from scenarios.cube.cli import build_parser, config_from_args
from scenarios.cube.config import ARROW_MAGNIFY, CubeConfig
from scenarios.cube.run import CubeRun, run
from scenarios.pipeline.cube_plan import UnreachableCubeError, cube_points
from scenarios.pipeline.paper_cube import CUBE_CORNER_MM, CUBE_EDGE_MM, CUBE_GRID

__all__ = [
    "ARROW_MAGNIFY",
    "CUBE_CORNER_MM",
    "CUBE_EDGE_MM",
    "CUBE_GRID",
    "SCENARIO",
    "CubeConfig",
    "CubeRun",
    "UnreachableCubeError",
    "build_parser",
    "config_from_args",
    "cube_points",
    "main",
    "run",
]
