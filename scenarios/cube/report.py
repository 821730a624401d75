"""The cube scenario's printed report and ``report.md``, beside the paper's numbers."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from calib.registration import METHODS
from calib.units import MM_PER_M
from scenarios.cube.config import PAPER_SENSOR_KEY, SENSOR_LABEL, CubeConfig
from scenarios.cube.transfer import TransferRun
from scenarios.cube.verdict import verdict
from scenarios.pipeline.measure import SENSORS
from scenarios.pipeline.registration import SensorRun
from scenarios.registration_warnings import add_to_report as add_warnings
from scenarios.report import Report, Table
from sim.cell import Cell

__all__ = ["build_report"]

_F4 = ".4f"


def _xyz(v: Sequence[float], fmt: str = ".3f") -> str:
    return ", ".join(format(float(x), fmt) for x in v)


def build_report(
    config: CubeConfig,
    cell: Cell,
    results: dict[str, Any],
    sensors: dict[str, SensorRun],
    transfer: TransferRun,
    paper: dict[str, Any],
) -> Report:
    """The printed report (text) and its markdown twin, tables beside the paper's."""
    rep = Report(f"Cube registration (Liu et al. 2016, sec. 4.1 and Table 4), seed {config.seed}")
    rep.paragraph(_cell_paragraph(config, results))
    for name, srun in sensors.items():
        rep.heading(_sensor_heading(name, srun, results["sensors"][name]))
        rep.table(_sensor_table(srun, results["sensors"][name], paper, name))
        split = _averaging_paragraph(name, srun)
        if split:
            rep.paragraph(split)
    rep.table(_tracker_vs_camera_table(results))
    rep.table(_table1(results, paper))
    for table in _table2_tables(results, sensors, paper):
        rep.table(table)
    sim = results["station_transfer"]["simulated"]
    rep.heading(
        "Station transfer (paper's sec. 4.3, Table 4): the tracker at two stations, five points"
    )
    rep.table(_common_points_table(config, sim))
    rep.table(_table4(results, transfer))
    rep.table(_transfer_monte_carlo_table(config, sim))
    n_regs = sum(len(srun.registrations) for srun in sensors.values())
    add_warnings(
        rep,
        results["registration_warnings"],
        f"the {n_regs} cube registrations and the {len(transfer.registrations)} of the "
        "station transfer",
    )
    rep.heading("Verdict")
    rep.paragraph(verdict(results))
    return rep


def _averaging_paragraph(name: str, srun: SensorRun) -> str | None:
    """Which part of a sensor's reported error averaged away over the repeats, which did not."""
    m = srun.measurement
    if m.cov_random is None or m.cov_systematic is None:
        return None
    idx = srun.index
    rand = float(np.sqrt(np.mean(np.trace(m.cov_random[idx], axis1=1, axis2=2))) * MM_PER_M)
    syst = float(np.sqrt(np.mean(np.trace(m.cov_systematic[idx], axis1=1, axis2=2))) * MM_PER_M)
    return (
        f"{SENSOR_LABEL[name]}, per point as the instrument reports it (RMS of the 3-D 1-sigma): "
        f"{rand:.4f} mm random, left after averaging {m.n_repeats} readings (it shrinks with "
        f"more repeats), and {syst:.4f} mm systematic, the same at every repeat of this station "
        "or rig calibration (more repeats do not reduce it; it is common to nearby points, so "
        "much of it moves the cloud as a whole)."
    )


#: Station-transfer methods in the column order of the paper's Table 4 (plus ``ml``).
_TRANSFER_ORDER: tuple[str, ...] = (
    "three_point",
    "rodrigues",
    "svd",
    "quaternion",
    "characteristic_line",
    "ml",
)


def _cell_paragraph(config: CubeConfig, results: dict[str, Any]) -> str:
    """The opening paragraph: the cell's error sources, the cube and the robot's own error."""
    cub = results["cube"]
    cc = config.cell
    return (
        f"Cell: KR 5 arc with {'6-DOF link errors, ' if cc.link_errors else ''}"
        f"{'joint offsets, ' if cc.joint_offsets else ''}"
        f"{'fixture error, ' if cc.fixture_error else ''}"
        f"gravity deflection {'on' if cc.gravity else 'off'}; tracker noise "
        f"'{cc.tracker_noise}', camera noise '{cc.camera_noise}'; {config.repeats} readings "
        f"averaged per point.\n"
        f"Cube: {cub['n_points']} points = {' x '.join(map(str, cub['grid']))} grid (x, y, z) "
        f"over a {config.edge_mm:g} mm cube, corner {_xyz(config.corner_mm, '.0f')} mm in the "
        f"base frame (the paper's first Table 2 point; x in 3 steps of 66.7 mm as the paper's "
        f"first four points); tool z axis fixed at {_xyz(cub['tool_z_in_base'])} (base frame), "
        f"towards the sensors; IK on the nominal model, max error "
        f"{cub['ik_max_position_error_um']:.2g} um.\n"
        f"Robot's own error over the cube (true target - nominal, simulator): "
        + "; ".join(
            f"{v['target']} RMS {v['rms_mm']:.3f} mm, max {v['max_mm']:.3f} mm "
            f"({v['geometric_only_rms_mm']:.3f} mm RMS without gravity sag)"
            for v in results["robot_error"].values()
        )
    )


def _sensor_heading(name: str, srun: SensorRun, s: dict[str, Any]) -> str:
    """The heading of one sensor's registration section: points measured, missing ones."""
    miss = f", {len(s['missing'])} missing ({srun.measurement.summary()})" if s["missing"] else ""
    return (
        f"Base -> {SENSOR_LABEL[name]} registration: {s['n_measured']} of {s['n_points']} "
        f"points measured{miss}"
    )


def _sensor_table(srun: SensorRun, s: dict[str, Any], paper: dict[str, Any], name: str) -> Table:
    """One sensor's residuals and true errors per method, with the paper's row.

    Args:
        srun: the sensor's run (statistics and timings per method).
        s: the sensor's entry of ``results["sensors"]``.
        paper: the paper's tables (``liu2016_tables.json``).
        name: the sensor's name (:data:`SENSORS`).
    """
    t = Table(
        f"{SENSOR_LABEL[name]}: residual delta = measured - transformed; true = against "
        "the simulator's T_sensor_base",
        [
            "method",
            "RMS/mm",
            "mean/mm",
            "max/mm",
            "mean dx/mm",
            "mean dy/mm",
            "mean dz/mm",
            "true rot/arcsec",
            "true transl/mm",
            "true TRE RMS/mm",
            "sensor-only TRE/mm",
            "time/us",
        ],
        formats={k: _F4 for k in range(1, 11)} | {7: ".2f", 11: ".0f"},
    )
    for method in METHODS:
        st = srun.stats[method]
        t.add_row(
            method,
            st["rms_mm"],
            st["mean_mm"],
            st["max_mm"],
            *st["mean_delta_mm"],
            st["true_rotation_error_arcsec"],
            st["true_translation_error_mm"],
            st["true_tre_rms_mm"],
            st["sensor_tre_rms_mm"],
            srun.times_s[method] * 1e6,
        )
    pd = s["paper"]
    t.add_row(
        "paper (char. line)",
        None,
        None,
        float(np.max(np.linalg.norm(pd["table2_delta_mm"], axis=1))),
        *pd["mean_delta_mm"],
        None,
        None,
        None,
        None,
        paper["table4_station_transfer"]["execution_time_s"]["characteristic_line"] * 1e6,
    )
    t.notes.append(
        "true transl = |t_est - t_true| (the base origin's error, 1 m from the cube); true "
        "TRE = error of the mapped cube points; sensor-only = against the same method on "
        "noise-free readings of the same robot. The paper row: its mean delta over all 80 "
        "points, its max |delta| of the four printed points, its Table 4 time."
    )
    return t


def _tracker_vs_camera_table(results: dict[str, Any]) -> Table:
    """The camera rig's errors over the tracker's, per method."""
    t = Table(
        "Camera rig / laser tracker (the paper: camera error about 10x the tracker's)",
        ["method", "residual RMS ratio", "true TRE ratio", "sensor-only TRE ratio"],
        formats={1: ".1f", 2: ".2f", 3: ".1f"},
    )
    for method in METHODS:
        r = results["tracker_vs_camera"][method]
        t.add_row(method, r["rms_ratio"], r["true_tre_ratio"], r["sensor_tre_ratio"])
    t.notes.append(
        "the true TRE of both sensors contains the same robot error that a rigid transform "
        "absorbs (robot's own error over the cube, above), so its ratio stays near 1 when that "
        "error dominates"
    )
    return t


def _table1(results: dict[str, Any], paper: dict[str, Any]) -> Table:
    """The characteristic line's coincidence parameters beside the paper's Table 1."""
    p1 = paper["table1_coincidence_parameters"]
    t = Table(
        "Characteristic-line coincidence parameters (paper's Table 1): ours | paper's",
        [
            "sensor",
            "step",
            "a",
            "b",
            "c",
            "alpha/deg",
            "beta/deg",
            "theta/deg",
            "paper a",
            "paper b",
            "paper c",
            "paper alpha",
            "paper beta",
            "paper theta",
        ],
        formats={k: ".5g" for k in range(2, 14)},
    )
    for name in SENSORS:
        for st, pp in zip(
            results["sensors"][name]["characteristic_line_steps"],
            p1[PAPER_SENSOR_KEY[name]],
            strict=False,
        ):
            t.add_row(
                SENSOR_LABEL[name],
                st["step"],
                st["a"],
                st["b"],
                st["c"],
                st["alpha_deg"],
                st["beta_deg"],
                st["theta_deg"],
                pp["a"],
                pp["b"],
                pp["c"],
                pp["alpha"],
                pp["beta"],
                pp["theta"],
            )
    t.notes.append(
        "our (a, b, c): the rotation axis C in the base frame, mm^2 for steps 1-2 (C = A' x A), "
        "mm for step 3 (line B); the paper does not state its units"
    )
    return t


def _table2_tables(
    results: dict[str, Any], sensors: dict[str, SensorRun], paper: dict[str, Any]
) -> list[Table]:
    """Per sensor the paper's Table 2 excerpt: our first four points, then the paper's."""
    t2 = paper["table2_first_points"]
    tables = []
    for name in SENSORS:
        pkey = PAPER_SENSOR_KEY[name]
        t = Table(
            f"Table 2 excerpt, robot -> {SENSOR_LABEL[name]} (characteristic line), mm: ours, "
            "then the paper's",
            [
                "",
                "point",
                "robot x, y, z",
                "measured x, y, z",
                "transformed x, y, z",
                "delta x, y, z",
            ],
        )
        for row in results["sensors"][name]["table2"]:
            t.add_row(
                "ours",
                row["point"],
                _xyz(row["robot_mm"], ".1f"),
                _xyz(row["measured_mm"]),
                _xyz(row["transformed_mm"]),
                _xyz(row["delta_mm"]),
            )
        if name == "camera_rig":
            t.notes.append(
                f"our robot point is the nominal position of the camera target "
                f"{sensors[name].target} on the fixture's side face, not the SMR's cube point"
            )
        for i in range(4):
            t.add_row(
                "paper",
                i,
                _xyz(t2["robot"][i], ".1f"),
                _xyz(t2[f"{pkey}_measured"][i]),
                _xyz(t2[f"{pkey}_transformed"][i]),
                _xyz(t2[f"{pkey}_delta"][i]),
            )
        tables.append(t)
    return tables


def _common_points_table(config: CubeConfig, sim: dict[str, Any]) -> Table:
    """The station transfer's common points in both tracker frames."""
    t = Table(
        "Common points, tracker frames (mm)",
        ["point", "station 1 x, y, z", "station 2 x, y, z"],
    )
    for i, (a, b) in enumerate(zip(sim["station1_mm"], sim["station2_mm"], strict=True)):
        t.add_row(i + 1, _xyz(a), _xyz(b))
    t.notes.append(
        f"station 2 = station 1 turned {config.station2_yaw_deg:g} deg about the vertical "
        f"through the cube centre; head at {_xyz(sim['station2_head_world_mm'], '.0f')} mm "
        "(world)"
    )
    return t


def _table4(results: dict[str, Any], transfer: TransferRun) -> Table:
    """The paper's Table 4 shape: per-point errors, RMS and times; simulated, paper, ours."""
    order = list(_TRANSFER_ORDER)
    sim = results["station_transfer"]["simulated"]
    pdat = results["station_transfer"]["paper_data"]["methods"]
    t = Table(
        "Table 4 shape: per-point |error| after station 1 -> station 2 (mm); ours (simulated) "
        "| paper's | ours on the paper's points",
        ["point"] + order,
        formats={k: _F4 for k in range(1, len(order) + 1)},
    )
    for i in range(len(sim["station1_mm"])):
        t.add_row(f"{i + 1} sim", *[sim["methods"][m]["per_point_mm"][i] for m in order])
    t.add_row("RMS sim", *[sim["methods"][m]["rms_mm"] for m in order])
    t.add_row("true TRE RMS sim", *[sim["methods"][m]["true_tre_rms_mm"] for m in order])
    t.add_row("time/ms sim", *[transfer.times_s[m] * 1e3 for m in order])
    for i in range(5):
        t.add_row(
            f"{i + 1} paper",
            *[
                None if pdat[m]["paper_per_point_mm"] is None else pdat[m]["paper_per_point_mm"][i]
                for m in order
            ],
        )
    t.add_row("RMS paper", *[pdat[m]["paper_rms_mm"] for m in order])
    t.add_row(
        "time/ms paper",
        *[
            None
            if pdat[m]["paper_execution_time_s"] is None
            else pdat[m]["paper_execution_time_s"] * 1e3
            for m in order
        ],
    )
    for i in range(5):
        t.add_row(f"{i + 1} ours on paper", *[pdat[m]["per_point_mm"][i] for m in order])
    t.add_row("RMS ours on paper", *[pdat[m]["rms_mm"] for m in order])
    t.notes.append("rodrigues = the paper's 'Rodrigo matrix'; ml is not in the paper")
    return t


def _transfer_monte_carlo_table(config: CubeConfig, sim: dict[str, Any]) -> Table:
    """The station transfer's mean errors over the Monte Carlo draws of tracker noise."""
    mc = sim["monte_carlo"]
    t = Table(
        f"Station transfer over {config.monte_carlo} draws of tracker noise (same robot, same "
        "stations)",
        ["method", "mean residual RMS/mm", "mean true TRE RMS/mm", "+- (1 s.e.)/mm"],
        formats={1: ".5f", 2: ".5f", 3: ".5f"},
    )
    for m in _TRANSFER_ORDER:
        t.add_row(
            m,
            mc[m]["residual_rms_mean_mm"],
            mc[m]["true_tre_rms_mean_mm"],
            mc[m]["true_tre_rms_sem_mm"],
        )
    return t
