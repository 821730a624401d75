"""The cube scenario's ``results.json`` content: SI becomes mm, degrees and arc-seconds here."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from calib import ik
from calib.registration import METHODS, Registration
from calib.units import MM2_PER_M2, MM_PER_M, UM_PER_M, to_deg
from models.kr5_arc import q_to_axes
from scenarios import io as sio
from scenarios.cube import SCENARIO
from scenarios.cube.config import PAPER_SENSOR_KEY, CubeConfig
from scenarios.cube.transfer import TransferRun, best_of, paper_transfer
from scenarios.pipeline.registration import SensorRun
from scenarios.registration_warnings import collect as collect_warnings
from sim.cell import Cell

__all__ = ["build_results", "table2_rows"]

Array = NDArray[np.float64]


def _steps_json(reg: Registration) -> list[dict[str, Any]]:
    steps = reg.details.get("steps", ())
    out = []
    for s in steps:
        # C = A' x A carries length^2 in steps 1-2
        scale = MM2_PER_M2 if s.index in (1, 2) else MM_PER_M
        out.append(
            {
                "step": int(s.index),
                "line": s.line,
                "a": float(s.axis[0] * scale),
                "b": float(s.axis[1] * scale),
                "c": float(s.axis[2] * scale),
                "axis_unit": "mm^2" if s.index in (1, 2) else "mm",
                "alpha_deg": float(to_deg(s.alpha)),
                "beta_deg": float(to_deg(s.beta)),
                "theta_deg": float(to_deg(s.theta)),
                "center_mm": (np.asarray(s.center) * MM_PER_M).tolist(),
            }
        )
    return out


def table2_rows(run: SensorRun, method: str = "characteristic_line", n: int = 4) -> list[dict]:
    """The paper's Table 2 excerpt for the first ``n`` measured points (mm)."""
    reg = run.registrations[method]
    rows = []
    for i in run.index[:n]:
        robot = run.nominal[i]
        measured = run.measurement.points[i]
        transformed = reg.apply(robot)
        rows.append(
            {
                "point": int(i),
                "robot_mm": (robot * MM_PER_M).tolist(),
                "measured_mm": (measured * MM_PER_M).tolist(),
                "transformed_mm": (transformed * MM_PER_M).tolist(),
                "delta_mm": ((measured - transformed) * MM_PER_M).tolist(),
            }
        )
    return rows


def _ratio(a: float, b: float) -> float | None:
    return a / b if b > 0 else None


def build_results(
    config: CubeConfig,
    cell: Cell,
    cube: Array,
    orientation: Array,
    plan: ik.IKResult,
    sensors: dict[str, SensorRun],
    transfer: TransferRun,
    paper: dict[str, Any],
) -> dict[str, Any]:
    """The results dictionary (the part of ``results.json`` outside ``"timing"``).

    Schema (lengths mm, angles deg or arcsec as named)::

        {"scenario": "cube_registration", "seed", "versions", "config", "cube",
         "sensors": {"tracker" | "camera_rig": {"target", "frame", "n_points", "n_measured",
             "missing": [{"point", "reason"}], "methods": {method: {"rms_mm", "mean_mm",
             "max_mm", "mean_delta_mm": [x, y, z], "true_rotation_error_deg",
             "true_rotation_error_arcsec", "true_translation_error_mm", "true_tre_rms_mm",
             "true_tre_max_mm", "sensor_tre_rms_mm", "n_points"}},
             "characteristic_line_steps": [...], "table2": [...], "true_T_sensor_base_mm",
             "paper": {...}}},
         "tracker_vs_camera": {method: {"rms_ratio", "true_tre_ratio", "sensor_tre_ratio"}},
         "station_transfer": {"simulated": {...}, "paper_data": {...}},
         "robot_error": {...},
         "registration_warnings": [{"registration", "method", "kind", "warning", "meaning",
             "action"}],
         "files": {...}, "timing": {...}}

    ``registration_warnings`` lists every ``Registration.warnings`` line of the cube's
    registrations (``registration`` = the sensor) and the station transfer's (``registration``
    = ``"station_transfer"``), empty when every check passed
    (:func:`scenarios.registration_warnings.collect`).

    ``time_us`` of each method is under ``timing.sensors.<sensor>.methods.<method>.time_us``
    (wall-clock, not reproducible).
    """
    return {
        "scenario": SCENARIO,
        "seed": int(config.seed),
        "versions": sio.versions(),
        "config": _config_json(config),
        "cube": _cube_json(config, cube, orientation, plan),
        "robot_error": _robot_error(cell, plan, sensors),
        "sensors": {name: _sensor_json(srun, paper, name) for name, srun in sensors.items()},
        "tracker_vs_camera": _tracker_vs_camera(sensors),
        "station_transfer": {
            "simulated": _transfer_json(transfer),
            "paper_data": paper_transfer(paper),
        },
        "registration_warnings": collect_warnings(
            {name: srun.registrations for name, srun in sensors.items()}
            | {"station_transfer": transfer.registrations}
        ),
    }


def _config_json(config: CubeConfig) -> dict[str, Any]:
    """The run's configuration: the cell's summary and the scenario's own options."""
    return {
        "cell": config.cell.summary(),
        "repeats": int(config.repeats),
        "camera_target": config.camera_target,
        "station2_yaw_deg": float(config.station2_yaw_deg),
        "monte_carlo_trials": int(config.monte_carlo),
    }


def _cube_json(
    config: CubeConfig, cube: Array, orientation: Array, plan: ik.IKResult
) -> dict[str, Any]:
    """The cube: its grid and points (mm), the tool axis and the nominal IK's quality."""
    return {
        "corner_mm": list(config.corner_mm),
        "edge_mm": float(config.edge_mm),
        "grid": list(config.grid),
        "n_points": len(cube),
        "points_mm": (cube * MM_PER_M).tolist(),
        "tool_z_in_base": orientation[:, 2].tolist(),
        "ik_max_position_error_um": float(np.max(plan.position_error_m) * UM_PER_M),
        "ik_converged": int(np.sum(plan.converged)),
        "q_cmd_deg_first": to_deg(plan.q[0]).tolist(),
        "kuka_axes_deg_first": q_to_axes(plan.q[0]).tolist(),
    }


def _robot_error(
    cell: Cell, plan: ik.IKResult, sensors: dict[str, SensorRun]
) -> dict[str, dict[str, Any]]:
    """Per sensor target the robot's own error over the cube (true - nominal, base frame, mm).

    ``geometric_only_rms_mm`` is the same robot without gravity deflection.
    """
    from sim.robot import SimRobot

    true_base = cell.robot.target_positions(plan.q, frame="base")
    rigid_base = SimRobot(
        cell.perturbation, gravity=False, base_pose=cell.T_world_base
    ).target_positions(plan.q, frame="base")
    robot_err = {}
    for name, srun in sensors.items():
        d = np.linalg.norm(true_base[srun.target] - srun.nominal, axis=1) * MM_PER_M
        g = np.linalg.norm(rigid_base[srun.target] - srun.nominal, axis=1) * MM_PER_M
        robot_err[name] = {
            "target": srun.target,
            "rms_mm": float(np.sqrt(np.mean(d**2))),
            "max_mm": float(np.max(d)),
            "geometric_only_rms_mm": float(np.sqrt(np.mean(g**2))),
        }
    return robot_err


def _sensor_json(srun: SensorRun, paper: dict[str, Any], name: str) -> dict[str, Any]:
    """One sensor's entry: points measured and missing, each method's statistics, Tables 1-2."""
    t2 = paper["table2_first_points"]
    pkey = PAPER_SENSOR_KEY[name]
    T = srun.T_true.copy()
    T[:3, 3] *= MM_PER_M
    return {
        "target": srun.target,
        "frame": srun.measurement.frame,
        "n_points": len(srun.nominal),
        "n_measured": int(srun.index.size),
        "missing": [{"point": i, "reason": r} for i, r in srun.measurement.missing().items()],
        "methods": srun.stats,
        "characteristic_line_steps": _steps_json(srun.registrations["characteristic_line"]),
        "table2": table2_rows(srun),
        "true_T_sensor_base_mm": T.tolist(),
        "paper": {
            "mean_delta_mm": t2[f"mean_delta_{pkey}_all_80"],
            "table2_delta_mm": t2[f"{pkey}_delta"],
        },
    }


def _tracker_vs_camera(sensors: dict[str, SensorRun]) -> dict[str, dict[str, float | None]]:
    """Per method the camera rig's residual, true and sensor-caused errors over the tracker's."""
    ratios = {}
    for method in METHODS:
        a, b = sensors["camera_rig"].stats[method], sensors["tracker"].stats[method]
        ratios[method] = {
            "rms_ratio": _ratio(a["rms_mm"], b["rms_mm"]),
            "true_tre_ratio": _ratio(a["true_tre_rms_mm"], b["true_tre_rms_mm"]),
            "sensor_tre_ratio": _ratio(a["sensor_tre_rms_mm"], b["sensor_tre_rms_mm"]),
        }
    return ratios


def _transfer_json(transfer: TransferRun) -> dict[str, Any]:
    """The simulated station transfer: points, true transform, per-method errors, rankings."""
    sim_best_res = best_of({m: s["rms_mm"] for m, s in transfer.stats.items()})
    sim_best_true = best_of({m: v["true_tre_rms_mean_mm"] for m, v in transfer.monte_carlo.items()})
    T12 = transfer.T_true.copy()
    T12[:3, 3] *= MM_PER_M
    return {
        "points_base_mm": (transfer.points_base * MM_PER_M).tolist(),
        "station1_mm": (transfer.station1.points * MM_PER_M).tolist(),
        "station2_mm": (transfer.station2.points * MM_PER_M).tolist(),
        "true_T_station2_station1_mm": T12.tolist(),
        "station2_head_world_mm": (transfer.tracker2.head_position * MM_PER_M).tolist(),
        "methods": transfer.stats,
        "monte_carlo": transfer.monte_carlo,
        "best_by_residual_rms": sim_best_res,
        "best_by_true_tre_monte_carlo": sim_best_true,
    }
