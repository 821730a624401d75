"""The regional scenario's ``results.json`` content: SI becomes mm and arc-seconds here."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from calib import transforms as tf
from calib.identification import Identification
from calib.units import MM_PER_M, UM_PER_M, to_arcsec, to_deg
from models.kr5_arc import SMR_OFFSET
from scenarios import io as sio
from scenarios.pipeline.calibration import IDENTIFIERS, SIMULTANEOUS
from scenarios.pipeline.regions import REGIONS
from scenarios.pipeline.registration import registration_error
from scenarios.regional import SCENARIO
from scenarios.regional.config import ALL_METHODS, AXIS_METHOD, PAPER, PRIMARY, RegionalConfig
from scenarios.regional.data import RegionalRun
from scenarios.registration_warnings import collect as collect_warnings
from sim.cell import Cell

__all__ = ["build_results", "delta_headline", "identifiability_statement"]

Array = NDArray[np.float64]


def _pct(ref: float | None, value: float | None) -> float | None:
    if ref is None or value is None or ref == 0:
        return None
    return 100.0 * (ref - value) / ref


def _sag_mm(cell: Cell, q: Array) -> float:
    """Mean displacement of the reflector caused by gravity sag alone (nominal geometry), mm."""
    q_true = cell.robot.deflected(q)
    d = cell.nominal.point(q_true, SMR_OFFSET) - cell.nominal.point(q, SMR_OFFSET)
    return float(np.mean(np.linalg.norm(d, axis=1)) * MM_PER_M)


def _ident_summary(ident: Identification) -> dict[str, Any]:
    rep = ident.identifiability
    return {
        "n_parameters": int(ident.n_parameters),
        "n_candidates": int(ident.n_candidates),
        "rank": int(ident.rank),
        "unidentifiable": list(ident.unidentifiable),
        "condition_number": rep.condition_number,
        "condition_number_identifiable": rep.condition_number_identifiable,
        "converged": bool(ident.converged),
        "stop_reason": ident.stop_reason,
        "iterations": int(ident.iterations),
        "residual_rms_mm": ident.residual_rms_m * MM_PER_M,
        "reduced_chi2": ident.reduced_chi2,
        "cost_history": np.asarray(ident.cost_history).tolist(),
    }


def _region_figures(stats: dict[str, Any]) -> dict[str, Any]:
    """One model's figures in one region: world frame first, then the tracker's and the base's."""
    keys = (
        "world_rms_mm",
        "world_mean_mm",
        "world_max_mm",
        "rms_mm",
        "base_frame_rms_mm",
        "n_measured",
        "ik_failures",
    )
    return {k: stats[k] for k in keys}


def build_results(config: RegionalConfig, r: RegionalRun) -> dict[str, Any]:
    """The results dictionary (``results.json``; see the module docstring for the errors)."""
    cell = r.cell
    uncal = r.uncalibrated.stats()
    methods = _methods_section(r, uncal)
    regions = _regions_section(r)
    axis_paper = r.compensation[f"{AXIS_METHOD}/paper"].stats()
    headline = _headline(axis_paper, methods["characteristic_line"]["identifiers"]["paper"])
    ident_sec = _identification_section(r)
    gauge: dict[str, Any] = {}
    if r.truth_fit is not None:
        ident_sec["dh_model_floor_mm"] = r.truth_fit.residual_rms_m * MM_PER_M
        gauge = _gauge(cell, r.truth_fit)
    cal = _calibration_section(config, r, uncal)
    axis_sec = _axis_rotation_section(config, r)
    return {
        "scenario": SCENARIO,
        "seed": int(config.seed),
        "versions": sio.versions(),
        "config": {
            "cell": cell.config.summary(),
            "repeats": int(config.repeats),
            "n_calibration": int(config.n_calibration),
            "n_candidates": int(config.n_candidates),
            "n_test": int(config.n_test),
            "regions": list(config.regions),
            "tilt_max_deg": float(config.tilt_max_deg),
            "roll_max_deg": float(config.roll_max_deg),
        },
        "regions": regions,
        "methods": methods,
        "headline": headline,
        "identification": ident_sec,
        "calibration": cal,
        "axis_rotation": axis_sec,
        "gauge": gauge,
        "paper": PAPER,
        # every Registration.warnings line of the cube registrations, with what it means
        "registration_warnings": collect_warnings({"tracker_cube": r.cube_run.registrations}),
    }


def _registration_errors(r: RegionalRun) -> dict[str, dict[str, float]]:
    """Every way of finding the base: the true rotation (arcsec) and translation (mm) error."""
    reg_err = {}
    for m, tb in r.T_base.items():
        rot, trans = registration_error(tb, r.T_true)
        reg_err[m] = {
            "true_rotation_error_arcsec": float(to_arcsec(rot)),
            "true_translation_error_mm": trans * MM_PER_M,
        }
    return reg_err


def _identifier_figures(r: RegionalRun, m: str, uncal: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """One way of finding the base: each identifier's compensation figures, mm and percent."""
    axis_paper = r.compensation[f"{AXIS_METHOD}/paper"].stats()
    axis_default = r.compensation[f"{AXIS_METHOD}/default"].stats()
    idents = {}
    for ident_name in IDENTIFIERS:
        key = f"{m}/{ident_name}"
        if key not in r.compensation:
            continue
        s = r.compensation[key].stats()
        ref = axis_paper if ident_name == "paper" else axis_default
        s["improvement_vs_axis_rotation_percent"] = _pct(ref["mean_error_mm"], s["mean_error_mm"])
        s["true_improvement_vs_axis_rotation_percent"] = _pct(
            ref["true_mean_error_mm"], s["true_mean_error_mm"]
        )
        s["improvement_vs_uncalibrated_percent"] = _pct(
            uncal["true_mean_error_mm"], s["true_mean_error_mm"]
        )
        s["identification_residual_rms_mm"] = (
            r.calibrated[key].identification.residual_rms_m * MM_PER_M
        )
        idents[ident_name] = s
    return idents


def _methods_section(r: RegionalRun, uncal: dict[str, Any]) -> dict[str, Any]:
    """``methods``: per way of finding the base, its registration error and compensation."""
    reg_err = _registration_errors(r)
    cube_stats = r.cube_run.stats
    axis_paper = r.compensation[f"{AXIS_METHOD}/paper"].stats()
    methods: dict[str, Any] = {}
    for m in ALL_METHODS:
        idents = _identifier_figures(r, m, uncal)
        head_name = "paper" if "paper" in idents else "default"
        head = idents[head_name]
        entry = {
            "identifier": head_name,
            "mean_error_mm": head["mean_error_mm"],
            "true_mean_error_mm": head["true_mean_error_mm"],
            "improvement_vs_axis_rotation_percent": _pct(
                axis_paper["mean_error_mm"], head["mean_error_mm"]
            ),
            "true_improvement_vs_axis_rotation_percent": _pct(
                axis_paper["true_mean_error_mm"], head["true_mean_error_mm"]
            ),
            "registration": reg_err[m],
            "identifiers": idents,
            "regions": {
                name: _region_figures(per[f"{m}/{head_name}"].stats())
                for name, per in r.regions.items()
            },
        }
        if m in cube_stats:
            entry["registration"]["cube_residual_rms_mm"] = cube_stats[m]["rms_mm"]
        methods[m] = entry
    return methods


def _regions_section(r: RegionalRun) -> dict[str, Any]:
    """``regions``: per test region, the paper's combination, uncalibrated and every model."""
    regions: dict[str, Any] = {}
    for name, per in r.regions.items():
        prim = per[PRIMARY].stats()
        un = per["uncalibrated"].stats()
        regions[name] = {
            "centre_mm": (REGIONS[name].centre_m * MM_PER_M).tolist(),
            "radius_mm": REGIONS[name].radius_m * MM_PER_M,
            "n_points": len(r.tests[name]),
            "rms_mm": prim["rms_mm"],
            "world_rms_mm": prim["world_rms_mm"],
            "world_mean_mm": prim["world_mean_mm"],
            "world_max_mm": prim["world_max_mm"],
            "base_frame_rms_mm": prim["base_frame_rms_mm"],
            "true_rms_mm": prim["true_rms_mm"],
            "noise_free_rms_mm": prim["noise_free_rms_mm"],
            "paper_rms_mm": PAPER["table3_rms_mm"][name],
            "uncalibrated_rms_mm": un["rms_mm"],
            "uncalibrated_true_rms_mm": un["true_rms_mm"],
            "gravity_sag_mean_mm": _sag_mm(r.cell, r.tests[name].q),
            "models": {k: ev.stats() for k, ev in per.items()},
            "no_gravity_rms_mm": None if r.no_gravity is None else r.no_gravity[name],
            "rejected_candidates": dict(sorted(r.tests[name].rejected.items())),
        }
    return regions


def _headline(axis_paper: dict[str, Any], line_paper: dict[str, Any]) -> dict[str, Any]:
    """delta_1 (method [19]) against delta_2 (characteristic line), paper identifier."""
    return {
        **delta_headline(
            axis_paper["mean_error_mm"],
            line_paper["mean_error_mm"],
            axis_paper["true_mean_error_mm"],
            line_paper["true_mean_error_mm"],
        ),
        "identifier": "paper",
        "paper": {k: PAPER[k] for k in ("delta_1_mm", "delta_2_mm", "improvement_percent")},
    }


def delta_headline(
    delta_1_mm: float | None,
    delta_2_mm: float | None,
    true_delta_1_mm: float | None,
    true_delta_2_mm: float | None,
) -> dict[str, float | None]:
    """The paper's headline: delta_1 against delta_2 and the improvement, seen and true.

    Args:
        delta_1_mm: mean compensated error after method [19] as the tracker sees it, mm.
        delta_2_mm: the same after the characteristic line, mm.
        true_delta_1_mm: ``delta_1`` in the simulator's truth, mm.
        true_delta_2_mm: ``delta_2`` in the simulator's truth, mm.

    Returns:
        The four figures and ``improvement_percent`` / ``true_improvement_percent``
        (``100 (delta_1 - delta_2) / delta_1``; ``None`` without a reference).
    """
    return {
        "delta_1_mm": delta_1_mm,
        "delta_2_mm": delta_2_mm,
        "improvement_percent": _pct(delta_1_mm, delta_2_mm),
        "true_delta_1_mm": true_delta_1_mm,
        "true_delta_2_mm": true_delta_2_mm,
        "true_improvement_percent": _pct(true_delta_1_mm, true_delta_2_mm),
    }


def _identification_section(r: RegionalRun) -> dict[str, Any]:
    """``identification``: the characteristic line's two fits and the simultaneous one."""
    return {
        "paper": _ident_summary(r.calibrated["characteristic_line/paper"].identification),
        "default": _ident_summary(r.calibrated["characteristic_line/default"].identification),
        "simultaneous": _ident_summary(r.calibrated[f"{SIMULTANEOUS}/default"].identification),
        "registration_for_tables": "characteristic_line",
        "statement": identifiability_statement(r),
    }


def _gauge(cell: Cell, truth_fit: Identification) -> dict[str, Any]:
    """``gauge``: the true joint-1 zero offset and d1 error that position data cannot see."""
    dth = float(truth_fit.model.dh[0, 0] - cell.nominal.dh[0, 0])
    dd = float(truth_fit.model.dh[0, 1] - cell.nominal.dh[0, 1])
    c = REGIONS["O"].centre_m
    moved = tf.apply(tf.homogeneous(tf.rot_z(dth), [0.0, 0.0, dd]), c)
    return {
        "theta1_offset_arcsec": float(to_arcsec(dth)),
        "d1_error_mm": dd * MM_PER_M,
        "error_at_O_mm": float(np.linalg.norm(moved - c) * MM_PER_M),
        "note": "true joint-1 zero offset and d1 error (D-H equivalent of the true robot): "
        "the part of the base frame position data cannot determine",
    }


def _calibration_section(
    config: RegionalConfig, r: RegionalRun, uncal: dict[str, Any]
) -> dict[str, Any]:
    """``calibration``: the calibration poses, their candidates and the planner's account."""
    plan = r.plan
    cal = {
        "n_poses": len(r.calibration),
        "region": "O",
        "planner": bool(config.planner),
        "n_candidates": len(r.candidates),
        "n_drawn": int(r.candidates.n_drawn),
        "rejected_candidates": dict(sorted(r.candidates.rejected.items())),
        "uncalibrated": uncal,
        "joint_span_deg": to_deg(np.ptp(r.calibration.q, axis=0)).tolist(),
    }
    if plan is not None:
        cal["plan"] = {
            "criterion": "D-optimal (log det of the identifiable-parameter information)",
            "parameters": list(plan.parameters),
            "o1": plan.o1,
            "o1_random_median": plan.random_o1_median,
            "o1_gain": plan.o1_gain,
            "condition_number": plan.condition_number,
            "condition_number_random_median": plan.random_condition_median,
            "condition_gain": plan.condition_gain,
            "log_det": plan.log_det,
            "log_det_random_median": plan.random_log_det_median,
            "exchanges": plan.exchanges,
        }
    return cal


def _axis_rotation_section(config: RegionalConfig, r: RegionalRun) -> dict[str, Any]:
    """``axis_rotation``: method [19]'s sweeps, fitted circles and predicted uncertainty."""
    ax = r.axis_registration
    return {
        "axes": list(ax.axes),
        "sweep_points": int(config.sweep_points),
        "sweep_span_deg": float(config.sweep_span_deg),
        "origin": config.sweep_origin,
        "circles": {
            str(j): {
                "radius_mm": c.radius * MM_PER_M,
                "plane_rms_um": c.plane_rms * UM_PER_M,
                "radial_rms_um": c.radial_rms * UM_PER_M,
                "normal_std_arcsec": float(to_arcsec(c.normal_std_rad)),
                "n_points": c.n_points,
            }
            for j, c in ax.circles.items()
        },
        "axes_angle_error_arcsec": float(to_arcsec(ax.axes_angle_error_rad)),
        "predicted_rotation_std_arcsec": float(to_arcsec(ax.rotation_std_rad)),
        "predicted_translation_std_mm": ax.translation_std_m * MM_PER_M,
    }


def identifiability_statement(r: RegionalRun) -> str:
    """What the calibration data could and could not determine, in D-H terms."""
    paper = r.calibrated["characteristic_line/paper"].identification
    default = r.calibrated["characteristic_line/default"].identification
    simul = r.calibrated[f"{SIMULTANEOUS}/default"].identification
    rep = paper.identifiability
    groups = "; ".join(
        f"{', '.join(g.parameters)} give {g.n_independent} independent direction(s)"
        for g in rep.groups
    )
    lines = [
        f"The paper's {paper.n_candidates} parameters (24 D-H + 3 fixture, base held) have rank "
        f"{paper.rank} on these {paper.residuals.shape[0]} poses, not {paper.n_candidates}: "
        f"{groups}. Link 6's theta, d, a, alpha move the reflector like the fixture offset, and "
        "with axes 2 and 3 parallel only d2 + d3 is observable; the pseudo-inverse returns a "
        "minimum-norm split of those combinations (values not individually meaningful: "
        f"{', '.join(paper.unidentifiable)}).",
        f"The default identifier uses Hayati's beta2 for the parallel pair and keeps a minimal "
        f"set of {default.n_parameters} parameters (removed: "
        f"{', '.join(p.name for p in default.removed)}); condition number of its scaled "
        f"Jacobian {default.identifiability.condition_number_identifiable:.4g}.",
        f"With the base estimated too ({SIMULTANEOUS}), {simul.n_parameters} parameters are "
        f"kept (removed: {', '.join(p.name for p in simul.removed)}): rotation about and "
        "translation along axis 1 trade with theta1 and d1, so position data fix the base frame "
        "only up to those two, whichever registration is used.",
    ]
    return " ".join(lines)
