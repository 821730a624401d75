"""Scenario ``python -m scenarios.regional_accuracy``: the paper's section 4.2 and Table 3.

Liu et al. (Sensors 2016, 16, 239) calibrate the KR 5 arc with 60 points in a region O (a
200 mm ball around (750, 0, 1000) mm, base frame), command 60 corrected positions, and compare
the mean position error after calibration when the sensor-to-base transform came from their
characteristic-line method (delta_2 = 0.200 mm) or from the axis-rotation method of their
ref. [19] (delta_1 = 0.436 mm): 45.8 percent better. Their Table 3 then shows the error grow in
five regions O1..O5 away from O. This scenario does the same in the virtual cell, where the
simulator also knows the truth.

The run
-------
1. **Cell**: :func:`scenarios.cell.build_cell` (perturbed robot with gravity deflection, laser
   tracker and camera rig at their default stations), seeded; the same cell as the cube scenario.
2. **Registrations** of the robot base to the tracker frame, one per method:

   * every method of :data:`calib.registration.METHODS`, from the cube scenario's 80 points
     (planned, driven and registered by the cube scenario's own functions:
     :func:`scenarios.cube_registration.cube_points`, ``tool_orientation``, ``plan_cube``,
     ``analyse_sensor``; nominal positions against the tracker's measurements);
   * ``axis_rotation``: the paper's comparison method [19] (:mod:`calib.axis_registration`):
     joints 1 and 2 swept one at a time about a pose in region O while the tracker follows the
     reflector; circles fitted; base frame built from the two axes and the nominal ``d1``;
   * ``simultaneous``: no separate registration: the default identifier estimates the base
     frame together with the kinematics from the calibration measurements in the tracker frame
     (started from a rigid fit of the nominal predictions to those measurements); the part of
     the base that position data cannot fix (rotation about and shift along axis 1) is put
     in the manufacturer's gauge, ``theta1`` and ``d1`` nominal (:func:`regauge_base`).

3. **Calibration poses** (:mod:`scenarios.poses`): 60 poses in region O, tool facing the tracker
   with random tilt (<= 20 deg) and roll (+-90 deg) so the wrist is exercised, reachable by the
   nominal model inside the joint limits and seen by the tracker (its own line-of-sight check);
   chosen by the D-optimal planner from 240 feasible candidates (``--random-poses`` for a random
   choice; the planner's gain over random is reported either way). Measured 20 times each.
4. **Identification** per registration: the measurements carried into the base frame, then the
   paper's 27-parameter identifier (Gauss-Newton with the pseudo-inverse, base held) and the
   default identifier (Hayati row, minimal parameter set, GLS Levenberg-Marquardt)
   (:func:`calib.identification.identify`).
5. **Compensation**: the 60 calibration targets commanded with IK on each identified model
   (:func:`calib.compensation.compensate`, seeded at the nominal commands), measured again.
   ``delta`` = mean position error of these 60 (the paper's Figure 8), as the tracker sees it
   through that method's registration and as the simulator's truth has it.
6. **Regions**: 60 fresh test poses per region O, O1..O5 (none within 10 mm of a calibration
   point), commanded with every calibrated model, measured by the tracker, carried into the base
   frame; RMS of the 3-D error per region, beside the paper's Table 3.

Errors reported (all mm):

* ``rms_mm`` / ``mean_error_mm``: what the tracker sees: measured point carried into the base
  frame by the method's registration, minus the target (the paper's quantity);
* ``true_rms_mm`` / ``true_mean_error_mm``: the simulator's true reflector position in the true
  base frame minus the target. It also contains the part of the base-frame estimate that
  position data cannot determine (rotation about and shift along axis 1 trade with ``theta1``
  and ``d1``), which no method can see;
* ``noise_free_rms_mm``: the true position seen through the method's registration (what a
  noise-free tracker would report): the accuracy in the frame the user works in.

Outputs (``--out``, default ``out/regional_accuracy/``): ``results.json`` (canonical JSON, same
seed same bytes, wall-clock figures only under ``"timing"``), ``calibration_dataset.csv`` (the
60 calibration poses as the tracker measured them, tracker frame, :mod:`calib.dataset` format),
``calibration_dataset_base.csv`` (the same carried into the base frame by the characteristic
line), ``identified_model.json`` (characteristic line + default identifier) and
``identified_model_paper.json`` (characteristic line + paper identifier) in the
:mod:`calib.model_io` format, ``report.md``, and ``regional_accuracy.rrd``.
"""

from __future__ import annotations

import argparse
import copy
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

import numpy as np
from numpy.typing import NDArray

from calib import model_io
from calib import transforms as tf
from calib.axis_registration import (
    AxisRegistration,
    AxisSweep,
    axis_sweep,
    register_by_axis_rotation,
)
from calib.compensation import compensate
from calib.dataset import Dataset
from calib.identification import Identification, hayati_model, identify
from calib.kinematics import KinematicModel
from calib.registration import METHODS, register
from models.kr5_arc import SMR_OFFSET
from scenarios import cube_registration as cube
from scenarios import io as sio
from scenarios import poses as poses_mod
from scenarios.cell import Cell, CellConfig, build_cell
from scenarios.report import Report, Table

__all__ = [
    "ALL_METHODS",
    "AXIS_METHOD",
    "IDENTIFIERS",
    "PAPER",
    "SCENARIO",
    "SIMULTANEOUS",
    "Calibrated",
    "RegionalConfig",
    "RegionalRun",
    "build_parser",
    "config_from_args",
    "main",
    "regauge_base",
    "run",
]

Array = NDArray[np.float64]

SCENARIO = "regional_accuracy"
#: The paper's comparison method [19] (base frame from single-axis rotations).
AXIS_METHOD = "axis_rotation"
#: Base frame estimated together with the kinematics (no separate registration).
SIMULTANEOUS = "simultaneous"
#: Every way of getting the base frame, in report order.
ALL_METHODS: tuple[str, ...] = (*METHODS, AXIS_METHOD, SIMULTANEOUS)
#: The identifiers of :func:`calib.identification.identify`, the paper's first.
IDENTIFIERS: tuple[str, ...] = ("paper", "default")
#: The combination the paper's Table 3 uses.
PRIMARY = "characteristic_line/paper"

#: The paper's figures (section 4.2, Table 3), mm and percent.
PAPER: dict[str, Any] = {
    "delta_1_mm": 0.436,
    "delta_2_mm": 0.200,
    "improvement_percent": 45.8,
    "table3_rms_mm": {"O": 0.200, "O1": 0.330, "O2": 0.360, "O3": 0.271, "O4": 0.335, "O5": 0.319},
}


# ----------------------------------------------------------------------------- configuration
@dataclass(frozen=True)
class RegionalConfig:
    """Everything a run depends on.

    Attributes:
        seed: the run's seed (:mod:`scenarios.cell` splits it into independent streams).
        cell: the virtual cell (robot errors, gravity, sensor noise presets).
        repeats: tracker readings averaged per point (the paper: 20).
        n_calibration: calibration poses in region O (the paper: 60).
        n_candidates: feasible candidates offered to the pose planner.
        planner: choose the calibration poses by D-optimality (else the first random ones).
        n_test: test poses per region (the paper: 60).
        regions: the regions evaluated (names of :data:`scenarios.poses.REGIONS`).
        tilt_max_deg: tool tilt from the tracker's line of sight (deg).
        roll_max_deg: tool roll about its axis (deg).
        sweep_points: poses per axis sweep of method [19].
        sweep_span_deg: total angle swept per axis (deg).
        sweep_axes: axes swept for method [19] (1 and 2; 3 optional).
        min_separation_mm: test points keep this far from every calibration point (mm).
        truth_poses: random poses of the noise-free, gravity-free fit that gives the D-H
            equivalent of the true robot (for the parameter-correction chart).
        gravity_counterpart: with gravity on, also run the paper's pipeline and the
            simultaneous estimate on the same robot, poses and seed without gravity, to say how
            much of the growth away from O the sag causes.
        paper_pinv_rcond: relative singular-value cut-off of the paper identifier's
            pseudo-inverse. ``calib.identification``'s default 1e-10 keeps the d2 - d3
            direction, which becomes weakly observable as soon as alpha2 moves off parallel, and
            Gauss-Newton then takes metre-sized steps along it and diverges whenever the data
            carry a registration error (seen on seed 0); 1e-6 cuts it, as a generalised inverse
            of a rank-22 problem should.
        arrow_magnify: error arrows are drawn this many times longer than the error.
        out_dir: output folder.
        json_path: extra copy of the results (``"-"``: standard output, which then carries
            the JSON alone: no report is printed), or ``None``.
        recording: write the Rerun recording.
        recording_path: ``.rrd`` path; ``None`` for ``<out_dir>/regional_accuracy.rrd``.
        viewer: extra viewer sinks (:class:`scenarios.recording.ViewerSinks`) or ``None``.
        quiet: do not print the report.
    """

    seed: int = 0
    cell: CellConfig = field(default_factory=CellConfig)
    repeats: int = 20
    n_calibration: int = 60
    n_candidates: int = 240
    planner: bool = True
    n_test: int = 60
    regions: tuple[str, ...] = tuple(poses_mod.REGIONS)
    tilt_max_deg: float = 20.0
    roll_max_deg: float = 90.0
    sweep_points: int = 9
    sweep_span_deg: float = 40.0
    sweep_axes: tuple[int, ...] = (1, 2)
    min_separation_mm: float = 10.0
    truth_poses: int = 150
    paper_pinv_rcond: float = 1e-6
    gravity_counterpart: bool = True
    arrow_magnify: float = 100.0
    out_dir: Path = Path("out") / SCENARIO
    json_path: str | None = None
    recording: bool = True
    recording_path: Path | None = None
    viewer: Any = None
    quiet: bool = False

    def __post_init__(self) -> None:
        for name in ("seed",):
            v = getattr(self, name)
            if int(v) != v or v < 0:
                raise ValueError(f"{name} must be a non-negative integer, got {v!r}")
        for name in ("repeats", "n_test", "sweep_points", "truth_poses"):
            v = getattr(self, name)
            if int(v) != v or v < 1:
                raise ValueError(f"{name} must be an integer >= 1, got {v!r}")
        if self.sweep_points < 4:
            raise ValueError(f"sweep_points must be >= 4 (a circle fit), got {self.sweep_points}")
        if int(self.n_calibration) != self.n_calibration or self.n_calibration < 10:
            raise ValueError(
                f"n_calibration must be an integer >= 10 (the default identifier has ~23 "
                f"parameters, 3 equations per pose), got {self.n_calibration!r}"
            )
        if self.n_candidates < self.n_calibration:
            raise ValueError(
                f"n_candidates ({self.n_candidates}) must be >= n_calibration "
                f"({self.n_calibration})"
            )
        regions = tuple(self.regions)
        unknown = [r for r in regions if r not in poses_mod.REGIONS]
        if unknown or not regions:
            raise ValueError(
                f"regions must be a non-empty subset of {list(poses_mod.REGIONS)}, got {regions}"
            )
        if "O" not in regions:
            regions = ("O", *regions)
        object.__setattr__(self, "regions", regions)
        axes = tuple(int(a) for a in self.sweep_axes)
        if not {1, 2} <= set(axes) or not set(axes) <= {1, 2, 3}:
            raise ValueError(f"sweep_axes must contain 1 and 2 (and optionally 3), got {axes}")
        object.__setattr__(self, "sweep_axes", tuple(sorted(set(axes))))
        if not 5.0 <= self.sweep_span_deg <= 120.0:
            raise ValueError(f"sweep_span_deg must be in [5, 120] deg, got {self.sweep_span_deg}")
        if not 0.0 <= self.tilt_max_deg < 30.0:
            raise ValueError(
                f"tilt_max_deg must be in [0, 30) deg (the SMR's acceptance cone), got "
                f"{self.tilt_max_deg}"
            )
        if not self.arrow_magnify > 0:
            raise ValueError(f"arrow_magnify must be > 0, got {self.arrow_magnify}")
        if not isinstance(self.cell, CellConfig):
            raise ValueError(f"cell must be a scenarios.cell.CellConfig, got {self.cell!r}")


# ----------------------------------------------------------------------------- data holders
@dataclass
class Calibrated:
    """One way of getting the base frame followed by one identifier.

    Attributes:
        key: ``"<method>/<identifier>"``.
        method: registration method (one of :data:`ALL_METHODS`).
        identifier: ``"paper"`` or ``"default"``.
        T_base_tracker: ``(4, 4)`` the estimate used to carry tracker points into the base frame.
        model: the identified model in the (estimated) base frame.
        target_offset: ``(3,)`` identified reflector position on the flange, m.
        identification: the :class:`calib.identification.Identification`.
    """

    key: str
    method: str
    identifier: str
    T_base_tracker: Array
    model: KinematicModel
    target_offset: Array
    identification: Identification


@dataclass
class Evaluation:
    """Targets commanded with one model and measured: errors per target, m."""

    q: Array
    measured_base: Array  # (N, 3) tracker points carried into the base frame (NaN if missed)
    truth_base: Array  # (N, 3) true positions, true base frame
    err_sensor: Array  # (N,) |measured_base - target| (NaN if missed)
    err_true: Array  # (N,) |truth_base - target|
    err_noise_free: Array  # (N,) |T_base_tracker_est @ truth_tracker - target|
    ik_failures: int

    def stats(self) -> dict[str, Any]:
        """RMS, mean, max in mm of each error kind."""
        out: dict[str, Any] = {"n_measured": int(np.sum(np.isfinite(self.err_sensor)))}
        for name, e in (
            ("", self.err_sensor),
            ("true_", self.err_true),
            ("noise_free_", self.err_noise_free),
        ):
            v = e[np.isfinite(e)]
            out[f"{name}rms_mm"] = float(np.sqrt(np.mean(v**2)) * 1e3) if v.size else None
            out[f"{name}mean_error_mm"] = float(np.mean(v) * 1e3) if v.size else None
            out[f"{name}max_mm"] = float(np.max(v) * 1e3) if v.size else None
        out["ik_failures"] = int(self.ik_failures)
        return out


@dataclass
class RegionalRun:
    """What :func:`run` returns (results as written, the report, files and the data)."""

    results: dict[str, Any]
    report: Report
    files: dict[str, Path]
    cell: Cell
    calibration: poses_mod.PoseSet
    plan: poses_mod.PlanResult | None
    calibrated: dict[str, Calibrated]
    compensation: dict[str, Evaluation]
    uncalibrated: Evaluation
    tests: dict[str, poses_mod.PoseSet]
    regions: dict[str, dict[str, Evaluation]]
    axis_registration: AxisRegistration
    truth_fit: Identification | None
    no_gravity: dict[str, dict[str, float]] | None = None


# ----------------------------------------------------------------------------- helpers
def _rot_cov(t: Array, cov: Array) -> Array:
    r = t[:3, :3]
    return np.einsum("ij,njk,lk->nil", r, cov, r)


def _registration_error(T_base_tracker: Array, T_true: Array) -> tuple[float, float]:
    d = T_base_tracker @ tf.inverse(T_true)
    return float(tf.rotation_angle(d[:3, :3])), float(np.linalg.norm(d[:3, 3]))


def _evaluate(
    cell: Cell,
    q: Array,
    targets: Array,
    T_base_tracker: Array,
    repeats: int,
    ik_failures: int = 0,
    *,
    measured_tracker: Array | None = None,
) -> Evaluation:
    """Command ``q``, measure with the tracker, and score against ``targets`` (base frame).

    ``measured_tracker`` reuses existing tracker readings ``(N, 3)`` instead of measuring.
    """
    if measured_tracker is None:
        measured_tracker = cell.measure_tracker(q, repeats=repeats).points
    meas_base = tf.apply(T_base_tracker, measured_tracker)  # NaN rows stay NaN
    truth_world = cell.robot.target_positions(q, frame="world")["smr"]
    truth_base = tf.apply(tf.inverse(cell.T_world_base), truth_world)
    truth_tracker = cell.truth_in(cell.tracker, truth_world)
    nf = tf.apply(T_base_tracker, truth_tracker)
    return Evaluation(
        q=q,
        measured_base=meas_base,
        truth_base=truth_base,
        err_sensor=np.linalg.norm(meas_base - targets, axis=1),
        err_true=np.linalg.norm(truth_base - targets, axis=1),
        err_noise_free=np.linalg.norm(nf - targets, axis=1),
        ik_failures=ik_failures,
    )


def _command(cal: Calibrated, ps: poses_mod.PoseSet) -> tuple[Array, int]:
    """Compensated joint commands for a pose set's targets on a calibrated model."""
    return _command_sets(cal, {"poses": ps})["poses"]


def _command_sets(
    cal: Calibrated, sets: Mapping[str, poses_mod.PoseSet]
) -> dict[str, tuple[Array, int]]:
    """:func:`_command` of several pose sets in one IK batch: ``{name: (q, IK failures)}``.

    Every target is solved from its own nominal command, so each set's commands are those of
    its own batch (a retry seeds a failed target from a solved neighbour, which may then lie in
    another set); one batch costs a fraction of one per set.
    """
    names = list(sets)
    q_nom = np.concatenate([sets[k].q for k in names])
    res = compensate(
        cal.model,
        np.concatenate([sets[k].positions for k in names]),
        cal.target_offset,
        seed=q_nom,
        orientations=np.concatenate([sets[k].rotations for k in names]),
        raise_unreachable=False,
        on_flip="report",
    )
    q = res.q.copy()
    bad = ~np.asarray(res.converged, dtype=bool)
    lo, hi = cal.model.joint_limits.T
    bad |= ~np.all((q >= lo) & (q <= hi), axis=1)
    q[bad] = q_nom[bad]  # fall back to the nominal command, counted as an IK failure
    out: dict[str, tuple[Array, int]] = {}
    start = 0
    for k in names:
        stop = start + sets[k].q.shape[0]
        out[k] = q[start:stop], int(np.sum(bad[start:stop]))
        start = stop
    return out


# ----------------------------------------------------------------------------- method [19]
def _sweep_reference(cell: Cell, facing: Array, chosen: poses_mod.PoseSet) -> Array:
    """Joint readings the sweeps start from: reflector at O's centre, facing the tracker.

    With the reflector aimed straight at the tracker, a sweep of +-span/2 turns it by at most
    span/2 from the beam, inside the acceptance cone. Falls back to the calibration pose
    nearest O's centre if that target is not reachable.
    """
    centre = poses_mod.REGIONS["O"].centre_m
    rot = cube.facing_rotation(facing - centre)
    q, ok, _ = poses_mod.feasible_poses(cell.nominal, centre[None], rot[None])
    if ok[0]:
        return q[0]
    k = int(np.argmin(np.linalg.norm(chosen.positions - centre, axis=1)))
    return chosen.q[k]


def _axis_rotation(
    cell: Cell, config: RegionalConfig, q_ref: Array
) -> tuple[AxisRegistration, dict[int, AxisSweep]]:
    """Sweep joints about ``q_ref``, measure with the tracker, fit circles, build the frame."""
    half = np.radians(config.sweep_span_deg) / 2.0
    lo, hi = cell.nominal.joint_limits.T
    sweeps: dict[int, AxisSweep] = {}
    for j in config.sweep_axes:
        centre = float(np.clip(q_ref[j - 1], lo[j - 1] + half, hi[j - 1] - half))
        q = axis_sweep(q_ref, j, centre + np.linspace(-half, half, config.sweep_points))
        m = cell.measure_tracker(q, repeats=config.repeats)
        pts, cov, idx = m.valid_points()
        if idx.size < 4:
            raise ValueError(
                f"method [19]: the tracker saw only {idx.size} of {len(q)} poses of the axis-{j} "
                f"sweep ({m.summary()}); lower --sweep-span or move the tracker"
            )
        sweeps[j] = AxisSweep(j, q[idx], pts, cov)
    return register_by_axis_rotation(sweeps, cell.nominal), sweeps


def regauge_base(model: KinematicModel, nominal: KinematicModel) -> tuple[Array, KinematicModel]:
    """Split a model identified in a sensor frame into ``T_sensor_base`` and a base-frame model.

    Position data fix the base frame only up to a rotation about and a shift along axis 1,
    which trade exactly with ``theta1`` and ``d1`` (``Rz`` and ``Tz`` commute, so
    ``B Rz(q1 + theta1) Tz(d1) = [B Rz(dtheta) Tz(dd)] Rz(q1 + theta1_nom) Tz(d1_nom)`` with
    ``dtheta = theta1 - theta1_nom``, ``dd = d1 - d1_nom``). The gauge chosen here is the
    manufacturer's: ``theta1`` and ``d1`` at their nominal values, the difference moved into
    the base, ``T_sensor_base = B Rz(dtheta) Tz(dd)``. The chain is unchanged.

    Returns:
        ``(T_sensor_base (4, 4), model with identity base in the base frame)``.
    """
    dh = np.array(model.dh)
    dtheta = dh[0, 0] - nominal.dh[0, 0]
    dd = dh[0, 1] - nominal.dh[0, 1]
    T_sb = model.base @ tf.homogeneous(tf.rot_z(dtheta), [0.0, 0.0, dd])
    dh[0, 0] = nominal.dh[0, 0]
    dh[0, 1] = nominal.dh[0, 1]
    return T_sb, model.with_(dh=dh, base=np.eye(4))


# ----------------------------------------------------------------------------- truth
def _truth_fit(cell: Cell, config: RegionalConfig, rng: np.random.Generator) -> Identification:
    """The D-H equivalent of the true robot: noise-free, gravity-free fit over the workspace."""
    from sim.robot import SimRobot

    robot = SimRobot(cell.perturbation, gravity=False, base_pose=cell.T_world_base)
    lo, hi = cell.nominal.joint_limits.T
    span_lo = np.maximum(lo, -np.pi)
    span_hi = np.minimum(hi, np.pi)
    q = span_lo + (span_hi - span_lo) * rng.random((config.truth_poses, 6))
    q[:, 4] = np.where(np.abs(q[:, 4]) < 0.2, 0.2 + np.abs(q[:, 4]), q[:, 4])
    pts = robot.target_positions(q, frame="base")["smr"]
    ds = Dataset(q=q, points=pts, target_offset=SMR_OFFSET, frame="base")
    return identify(ds, cell.nominal, "default", use_covariance=False)


def _gravity_free_counterpart(
    config: RegionalConfig,
    cube_q: Array,
    cube_nominal: Array,
    chosen: poses_mod.PoseSet,
    tests: dict[str, poses_mod.PoseSet],
    noise_states: dict[str, Any],
) -> dict[str, dict[str, float]]:
    """Tracker RMS per region of the paper's pipeline and the simultaneous estimate, no gravity.

    Same seed (so the same robot errors), same cube, calibration and test poses, and the same
    tracker noise draws for the cube and the calibration measurements (the generator states
    of the main run are replayed); only the gravity deflection is off. Returns
    ``{region: {PRIMARY: mm, "simultaneous/default": mm}}``.
    """
    cell = build_cell(config.cell.with_(gravity=False), config.seed)
    nominal = cell.nominal

    def replay(name: str) -> np.random.Generator:
        bg = np.random.PCG64()
        bg.state = noise_states[name]
        return np.random.Generator(bg)

    cube_meas = cell.measure_tracker(cube_q, repeats=config.repeats, rng=replay("cube"))
    pts, _, idx = cube_meas.valid_points()
    T_cl = tf.inverse(register(cube_nominal[idx], pts, "characteristic_line").transform)
    m = cell.measure_tracker(chosen.q, repeats=config.repeats, rng=replay("calibration"))
    y, c = m.points, m.cov
    ds = Dataset(
        q=chosen.q, points=tf.apply(T_cl, y), cov=_rot_cov(T_cl, c), target_offset=SMR_OFFSET
    )
    ident_p = identify(ds, nominal, "paper", pinv_rcond=config.paper_pinv_rcond)
    start = register(nominal.point(chosen.q, SMR_OFFSET), y, "svd")
    ds_tr = Dataset(q=chosen.q, points=y, cov=c, target_offset=SMR_OFFSET, frame="tracker")
    ident_s = identify(ds_tr, nominal.with_(base=start.transform), "default", estimate_base=True)
    T_tb, model_s = regauge_base(ident_s.model, nominal)
    cals = {
        PRIMARY: Calibrated(
            PRIMARY,
            "characteristic_line",
            "paper",
            T_cl,
            ident_p.model,
            np.asarray(ident_p.target_offset),
            ident_p,
        ),
        f"{SIMULTANEOUS}/default": Calibrated(
            f"{SIMULTANEOUS}/default",
            SIMULTANEOUS,
            "default",
            tf.inverse(T_tb),
            model_s,
            np.asarray(ident_s.target_offset),
            ident_s,
        ),
    }
    out: dict[str, dict[str, float]] = {}
    commands = {key: _command_sets(cal, tests) for key, cal in cals.items()}
    for name, ps in tests.items():
        out[name] = {}
        for key, cal in cals.items():
            q, fails = commands[key][name]
            ev = _evaluate(cell, q, ps.positions, cal.T_base_tracker, config.repeats, fails)
            out[name][key] = ev.stats()["rms_mm"]
    return out


# ----------------------------------------------------------------------------- run
def run(
    config: RegionalConfig | None = None,
    *,
    clock: Callable[[], float] = time.perf_counter,
    stream: TextIO | None = None,
) -> RegionalRun:
    """Run the scenario (module docstring) and write its files.

    Args:
        config: the run's configuration; default :class:`RegionalConfig()`.
        clock: wall clock for the timing figures (s).
        stream: where the report is printed (default standard output).

    Returns:
        :class:`RegionalRun`.

    Raises:
        scenarios.io.OutputFolderError: the output folder cannot be written (before any work).
        scenarios.cube_registration.UnreachableCubeError: the registration cube is unreachable.
        ValueError: a region without enough feasible poses, a sweep the tracker cannot follow.
    """
    config = RegionalConfig() if config is None else config
    stream = sys.stdout if stream is None else stream
    t0 = clock()
    phases: dict[str, float] = {}
    out_dir = sio.ensure_writable_dir(config.out_dir)
    rec_path = sio.recording_path(config.recording_path, out_dir, SCENARIO)
    if config.recording:
        sio.ensure_writable_dir(rec_path.parent, argument="--save")

    cell = build_cell(config.cell, config.seed)
    nominal = cell.nominal
    pose_rng, truth_rng = cell.rngs["scenario"].spawn(2)
    T_true = cell.T_base(cell.tracker)  # T_base_tracker
    facing = tf.apply(tf.inverse(cell.T_world_base), cell.tracker.head_position)
    visible = poses_mod.tracker_visibility(cell.robot, cell.tracker)

    # -- 1. cube registrations (the cube scenario's functions)
    cube_cfg = cube.CubeConfig()
    cube_pts = cube.cube_points(
        np.asarray(cube_cfg.corner_mm) * 1e-3, cube_cfg.edge_mm * 1e-3, cube_cfg.grid
    )
    # only the tracker measures in this scenario: face it alone
    orientation = cube.tool_orientation(cell, cube_pts, sensors=(cell.tracker,))
    cube_plan = cube.plan_cube(cell, cube_pts, orientation)
    noise_states = {"cube": copy.deepcopy(cell.rngs["tracker"].bit_generator.state)}
    cube_meas = cell.measure_tracker(cube_plan.q, repeats=config.repeats)
    cube_nominal = nominal.point(cube_plan.q, SMR_OFFSET)
    cube_truth = cell.truth_in(
        cell.tracker, cell.robot.target_positions(cube_plan.q, frame="world")["smr"]
    )
    cube_run = cube.analyse_sensor(
        "tracker",
        "smr",
        cube_meas,
        cube_nominal,
        cube_truth,
        tf.inverse(T_true),
        timing_calls=1,
        clock=clock,
    )
    T_base: dict[str, Array] = {m: tf.inverse(cube_run.registrations[m].transform) for m in METHODS}
    phases["cube_registration"] = clock() - t0

    # -- 2. calibration poses
    t = clock()
    chosen, plan, candidates = poses_mod.calibration_poses(
        nominal,
        pose_rng,
        facing_point=facing,
        visible=visible,
        n=config.n_calibration,
        n_candidates=config.n_candidates,
        planner=config.planner,
        planner_model=hayati_model(nominal),
        tilt_max_deg=config.tilt_max_deg,
        roll_max_deg=config.roll_max_deg,
    )
    phases["calibration_poses"] = clock() - t

    # -- 3. method [19]: sweeps about the calibration pose nearest the centre of O
    t = clock()
    axis_reg, sweeps = _axis_rotation(cell, config, _sweep_reference(cell, facing, chosen))
    T_base[AXIS_METHOD] = axis_reg.T_base_sensor
    phases["axis_rotation"] = clock() - t

    # -- 4. calibration measurements and identification per method
    t = clock()
    noise_states["calibration"] = copy.deepcopy(cell.rngs["tracker"].bit_generator.state)
    cal_meas = cell.measure_tracker(chosen.q, repeats=config.repeats)
    cal_meas.require_all_valid()
    q_cal = chosen.q
    y_tr, c_tr = cal_meas.points, cal_meas.cov
    calibrated: dict[str, Calibrated] = {}
    for method in (*METHODS, AXIS_METHOD):
        tb = T_base[method]
        ds = Dataset(
            q=q_cal,
            points=tf.apply(tb, y_tr),
            cov=_rot_cov(tb, c_tr),
            target_offset=SMR_OFFSET,
            frame="base",
        )
        for ident_name in IDENTIFIERS:
            opts = {"pinv_rcond": config.paper_pinv_rcond} if ident_name == "paper" else {}
            ident = identify(ds, nominal, ident_name, **opts)
            key = f"{method}/{ident_name}"
            calibrated[key] = Calibrated(
                key, method, ident_name, tb, ident.model, np.asarray(ident.target_offset), ident
            )
    # simultaneous: start from a rigid fit of the nominal predictions to the measurements
    start = register(nominal.point(q_cal, SMR_OFFSET), y_tr, "svd")  # T_tracker_base
    ds_tr = Dataset(q=q_cal, points=y_tr, cov=c_tr, target_offset=SMR_OFFSET, frame="tracker")
    ident = identify(ds_tr, nominal.with_(base=start.transform), "default", estimate_base=True)
    T_tb, model_b = regauge_base(ident.model, nominal)
    key = f"{SIMULTANEOUS}/default"
    calibrated[key] = Calibrated(
        key,
        SIMULTANEOUS,
        "default",
        tf.inverse(T_tb),
        model_b,
        np.asarray(ident.target_offset),
        ident,
    )
    T_base[SIMULTANEOUS] = tf.inverse(T_tb)
    phases["identification"] = clock() - t

    # -- 5. compensation: the calibration targets commanded with every model
    t = clock()
    # uncalibrated: the calibration measurements themselves (nominal commands), seen through
    # the characteristic-line registration
    uncal = _evaluate(
        cell, q_cal, chosen.positions, T_base["characteristic_line"], 1, measured_tracker=y_tr
    )
    comp: dict[str, Evaluation] = {}
    for key, cal in calibrated.items():
        q, fails = _command(cal, chosen)
        comp[key] = _evaluate(cell, q, chosen.positions, cal.T_base_tracker, config.repeats, fails)
    phases["compensation"] = clock() - t

    # -- 6. regions
    t = clock()
    tests: dict[str, poses_mod.PoseSet] = {}
    regions: dict[str, dict[str, Evaluation]] = {}
    for name in config.regions:
        tests[name] = poses_mod.region_test_poses(
            nominal,
            name,
            pose_rng,
            facing_point=facing,
            visible=visible,
            n=config.n_test,
            exclude=chosen.positions,
            min_separation_m=config.min_separation_mm * 1e-3,
            tilt_max_deg=config.tilt_max_deg,
            roll_max_deg=config.roll_max_deg,
        )
    # Every model's commands for all regions in one IK batch; then the measurements, region by
    # region in the same order as always (the tracker's noise draws follow that order).
    commands = {key: _command_sets(cal, tests) for key, cal in calibrated.items()}
    for name, ps in tests.items():
        per: dict[str, Evaluation] = {
            "uncalibrated": _evaluate(
                cell, ps.q, ps.positions, T_base["characteristic_line"], config.repeats
            )
        }
        for key, cal in calibrated.items():
            q, fails = commands[key][name]
            per[key] = _evaluate(cell, q, ps.positions, cal.T_base_tracker, config.repeats, fails)
        regions[name] = per
    phases["regions"] = clock() - t

    t = clock()
    truth_fit = _truth_fit(cell, config, truth_rng)
    phases["truth_fit"] = clock() - t
    t = clock()
    no_gravity = (
        _gravity_free_counterpart(config, cube_plan.q, cube_nominal, chosen, tests, noise_states)
        if cell.config.gravity and config.gravity_counterpart
        else None
    )
    phases["gravity_free_counterpart"] = clock() - t

    run_data = RegionalRun(
        results={},
        report=Report("Regional accuracy (Liu et al. 2016, section 4.2 and Table 3)"),
        files={},
        cell=cell,
        calibration=chosen,
        plan=plan,
        calibrated=calibrated,
        compensation=comp,
        uncalibrated=uncal,
        tests=tests,
        regions=regions,
        axis_registration=axis_reg,
        truth_fit=truth_fit,
        no_gravity=no_gravity,
    )
    extras = {
        "T_true": T_true,
        "T_base": T_base,
        "cube_run": cube_run,
        "candidates": candidates,
        "sweeps": sweeps,
        "cal_meas": cal_meas,
        "cube_q": cube_plan.q,
    }
    results = build_results(config, run_data, extras)
    report = build_report(config, run_data, results)
    run_data.results = results
    run_data.report = report

    # -- files: datasets and models first, results last
    t = clock()
    files: dict[str, Path] = {}
    meta = {"sensor": "laser_tracker", "seed": str(config.seed), "scenario": SCENARIO}
    files["calibration_dataset"] = Dataset(
        q=q_cal,
        points=y_tr,
        cov=c_tr,
        target_offset=SMR_OFFSET,
        frame="tracker",
        metadata=dict(meta),
    ).to_csv(out_dir / "calibration_dataset.csv")
    tb = T_base["characteristic_line"]
    files["calibration_dataset_base"] = Dataset(
        q=q_cal,
        points=tf.apply(tb, y_tr),
        cov=_rot_cov(tb, c_tr),
        target_offset=SMR_OFFSET,
        frame="base",
        metadata={**meta, "registration": "characteristic_line"},
    ).to_csv(out_dir / "calibration_dataset_base.csv")
    prov = {
        "scenario": SCENARIO,
        "seed": int(config.seed),
        "dataset": "calibration_dataset_base.csv",
        "registration": "characteristic_line",
        "sensor": "laser_tracker",
    }
    files["identified_model"] = model_io.save_json(
        calibrated["characteristic_line/default"].identification,
        out_dir / "identified_model.json",
        provenance=prov,
    )
    files["identified_model_paper"] = model_io.save_json(
        calibrated["characteristic_line/paper"].identification,
        out_dir / "identified_model_paper.json",
        provenance=prov,
    )
    files["report_md"] = sio.atomic_write_text(out_dir / "report.md", report.markdown())
    if config.recording:
        files["recording"] = write_recording(rec_path, config, run_data, extras)
    phases["files_and_recording"] = clock() - t
    phases["total"] = clock() - t0
    results["files"] = sio.files_listing(files, out_dir)
    results["timing"] = {
        "phases_s": phases,
        "note": "wall-clock figures vary between runs; everything outside 'timing' is "
        "byte-identical for the same seed",
    }
    files.update(sio.write_results(out_dir, results, config.json_path, stream))
    run_data.files = files
    if not config.quiet and config.json_path != "-":  # "-": standard output is the JSON's
        stream.write(report.text())
        stream.write(_files_footer(files, phases["total"]))
        stream.flush()
    return run_data


def _files_footer(files: dict[str, Path], total_s: float) -> str:
    lines = ["", f"files written ({total_s:.1f} s):"]
    for k, v in sorted(files.items()):
        lines.append(f"  {k:<24} {v}")
    return "\n".join(lines) + "\n"


# ----------------------------------------------------------------------------- results
def _pct(ref: float | None, value: float | None) -> float | None:
    if ref is None or value is None or ref == 0:
        return None
    return 100.0 * (ref - value) / ref


def _sag_mm(cell: Cell, q: Array) -> float:
    """Mean displacement of the reflector caused by gravity sag alone (nominal geometry), mm."""
    q_true = cell.robot.deflected(q)
    d = cell.nominal.point(q_true, SMR_OFFSET) - cell.nominal.point(q, SMR_OFFSET)
    return float(np.mean(np.linalg.norm(d, axis=1)) * 1e3)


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
        "residual_rms_mm": ident.residual_rms_m * 1e3,
        "reduced_chi2": ident.reduced_chi2,
        "cost_history": np.asarray(ident.cost_history).tolist(),
    }


def build_results(config: RegionalConfig, r: RegionalRun, extras: dict[str, Any]) -> dict[str, Any]:
    """The results dictionary (``results.json``; see the module docstring for the errors)."""
    T_true = extras["T_true"]
    cell = r.cell
    reg_err = {}
    for m, tb in extras["T_base"].items():
        rot, trans = _registration_error(tb, T_true)
        reg_err[m] = {
            "true_rotation_error_arcsec": float(np.degrees(rot) * 3600.0),
            "true_translation_error_mm": trans * 1e3,
        }
    cube_stats = extras["cube_run"].stats
    uncal = r.uncalibrated.stats()
    methods: dict[str, Any] = {}
    axis_paper = r.compensation[f"{AXIS_METHOD}/paper"].stats()
    axis_default = r.compensation[f"{AXIS_METHOD}/default"].stats()
    for m in ALL_METHODS:
        idents = {}
        for ident_name in IDENTIFIERS:
            key = f"{m}/{ident_name}"
            if key not in r.compensation:
                continue
            s = r.compensation[key].stats()
            ref = axis_paper if ident_name == "paper" else axis_default
            s["improvement_vs_axis_rotation_percent"] = _pct(
                ref["mean_error_mm"], s["mean_error_mm"]
            )
            s["true_improvement_vs_axis_rotation_percent"] = _pct(
                ref["true_mean_error_mm"], s["true_mean_error_mm"]
            )
            s["improvement_vs_uncalibrated_percent"] = _pct(
                uncal["true_mean_error_mm"], s["true_mean_error_mm"]
            )
            s["identification_residual_rms_mm"] = (
                r.calibrated[key].identification.residual_rms_m * 1e3
            )
            idents[ident_name] = s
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
        }
        if m in cube_stats:
            entry["registration"]["cube_residual_rms_mm"] = cube_stats[m]["rms_mm"]
        methods[m] = entry

    regions: dict[str, Any] = {}
    for name, per in r.regions.items():
        prim = per[PRIMARY].stats()
        un = per["uncalibrated"].stats()
        regions[name] = {
            "centre_mm": (poses_mod.REGIONS[name].centre_m * 1e3).tolist(),
            "radius_mm": poses_mod.REGIONS[name].radius_m * 1e3,
            "n_points": len(r.tests[name]),
            "rms_mm": prim["rms_mm"],
            "true_rms_mm": prim["true_rms_mm"],
            "noise_free_rms_mm": prim["noise_free_rms_mm"],
            "paper_rms_mm": PAPER["table3_rms_mm"][name],
            "uncalibrated_rms_mm": un["rms_mm"],
            "uncalibrated_true_rms_mm": un["true_rms_mm"],
            "gravity_sag_mean_mm": _sag_mm(cell, r.tests[name].q),
            "models": {k: ev.stats() for k, ev in per.items()},
            "no_gravity_rms_mm": None if r.no_gravity is None else r.no_gravity[name],
            "rejected_candidates": dict(sorted(r.tests[name].rejected.items())),
        }
    d1 = axis_paper["mean_error_mm"]
    d2 = methods["characteristic_line"]["identifiers"]["paper"]["mean_error_mm"]
    d1t = axis_paper["true_mean_error_mm"]
    d2t = methods["characteristic_line"]["identifiers"]["paper"]["true_mean_error_mm"]
    headline = {
        "delta_1_mm": d1,
        "delta_2_mm": d2,
        "improvement_percent": _pct(d1, d2),
        "true_delta_1_mm": d1t,
        "true_delta_2_mm": d2t,
        "true_improvement_percent": _pct(d1t, d2t),
        "identifier": "paper",
        "paper": {k: PAPER[k] for k in ("delta_1_mm", "delta_2_mm", "improvement_percent")},
    }
    cl_paper = r.calibrated["characteristic_line/paper"].identification
    cl_default = r.calibrated["characteristic_line/default"].identification
    ident_sec = {
        "paper": _ident_summary(cl_paper),
        "default": _ident_summary(cl_default),
        "simultaneous": _ident_summary(r.calibrated[f"{SIMULTANEOUS}/default"].identification),
        "registration_for_tables": "characteristic_line",
        "statement": identifiability_statement(r),
    }
    gauge: dict[str, Any] = {}
    if r.truth_fit is not None:
        ident_sec["dh_model_floor_mm"] = r.truth_fit.residual_rms_m * 1e3
        dth = float(r.truth_fit.model.dh[0, 0] - cell.nominal.dh[0, 0])
        dd = float(r.truth_fit.model.dh[0, 1] - cell.nominal.dh[0, 1])
        c = poses_mod.REGIONS["O"].centre_m
        moved = tf.apply(tf.homogeneous(tf.rot_z(dth), [0.0, 0.0, dd]), c)
        gauge = {
            "theta1_offset_arcsec": float(np.degrees(dth) * 3600.0),
            "d1_error_mm": dd * 1e3,
            "error_at_O_mm": float(np.linalg.norm(moved - c) * 1e3),
            "note": "true joint-1 zero offset and d1 error (D-H equivalent of the true robot): "
            "the part of the base frame position data cannot determine",
        }
    plan = r.plan
    cal = {
        "n_poses": len(r.calibration),
        "region": "O",
        "planner": bool(config.planner),
        "n_candidates": len(extras["candidates"]),
        "n_drawn": int(extras["candidates"].n_drawn),
        "rejected_candidates": dict(sorted(extras["candidates"].rejected.items())),
        "uncalibrated": uncal,
        "joint_span_deg": np.degrees(np.ptp(r.calibration.q, axis=0)).tolist(),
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
    ax = r.axis_registration
    axis_sec = {
        "axes": list(ax.axes),
        "sweep_points": int(config.sweep_points),
        "sweep_span_deg": float(config.sweep_span_deg),
        "circles": {
            str(j): {
                "radius_mm": c.radius * 1e3,
                "plane_rms_um": c.plane_rms * 1e6,
                "radial_rms_um": c.radial_rms * 1e6,
                "normal_std_arcsec": float(np.degrees(c.normal_std_rad) * 3600),
                "n_points": c.n_points,
            }
            for j, c in ax.circles.items()
        },
        "axes_angle_error_arcsec": float(np.degrees(ax.axes_angle_error_rad) * 3600),
        "predicted_rotation_std_arcsec": float(np.degrees(ax.rotation_std_rad) * 3600),
        "predicted_translation_std_mm": ax.translation_std_m * 1e3,
    }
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


# ----------------------------------------------------------------------------- report
def _f(x: float | None, fmt: str = ".3f") -> str:
    return "-" if x is None else format(x, fmt)


def build_report(config: RegionalConfig, r: RegionalRun, res: dict[str, Any]) -> Report:
    """The printed report (text and markdown)."""
    rep = Report("Regional accuracy: calibration in region O, accuracy in O..O5 (Liu et al. 2016)")
    cell = r.cell
    cs = cell.config.summary()

    def onoff(v: bool) -> str:
        return "on" if v else "off"

    rep.paragraph(
        f"seed {config.seed}; robot errors: links {onoff(cs['link_errors'])}, joint offsets "
        f"{onoff(cs['joint_offsets'])}, fixture {onoff(cs['fixture_error'])}"
        f"{' (D-H expressible only)' if cs['perturbation']['dh_expressible_only'] else ''}, "
        f"gravity deflection {onoff(cs['gravity'])}; tracker noise '{cs['tracker_noise']}', "
        f"{config.repeats} readings per point."
    )
    cal = res["calibration"]
    rep.heading("Calibration poses (region O)")
    text = (
        f"{cal['n_poses']} poses in a 200 mm ball around (750, 0, 1000) mm, tool facing the "
        f"tracker with tilt <= {config.tilt_max_deg:g} deg and roll +-{config.roll_max_deg:g} "
        f"deg; joint spans (deg): "
        + ", ".join(f"q{i + 1} {v:.0f}" for i, v in enumerate(cal["joint_span_deg"]))
        + f". Chosen {'by the D-optimal planner' if config.planner else 'at random'} from "
        f"{cal['n_candidates']} feasible candidates ({cal['n_drawn']} drawn; rejected: "
        + (", ".join(f"{k} {v}" for k, v in cal["rejected_candidates"].items()) or "none")
        + ")."
    )
    rep.paragraph(text)
    if r.plan is not None:
        rep.paragraph(r.plan.summary())

    rep.heading("Base-frame registration (tracker to robot base)")
    t = Table(
        "True error of each registration (simulator truth)",
        ["method", "cube residual RMS / mm", "rotation / arcsec", "translation / mm"],
        formats={1: ".4f", 2: ".2f", 3: ".4f"},
    )
    for m in ALL_METHODS:
        e = res["methods"][m]["registration"]
        t.add_row(
            m,
            e.get("cube_residual_rms_mm"),
            e["true_rotation_error_arcsec"],
            e["true_translation_error_mm"],
        )
    t.notes.append(
        "cube methods: 80 cube points, nominal positions against the tracker; axis_rotation: "
        "method [19], joints "
        + " and ".join(str(a) for a in config.sweep_axes)
        + f" swept {config.sweep_span_deg:g} deg in {config.sweep_points} steps; "
        "simultaneous: base identified with the kinematics, its unobservable rotation about and "
        "shift along axis 1 in the gauge theta1, d1 = nominal"
    )
    rep.table(t)
    rep.paragraph(r.axis_registration.report())

    rep.heading("Identification (60 poses, each registration)")
    t = Table(
        "Identification per registration and identifier",
        ["method", "identifier", "params", "rank", "residual RMS / mm", "iterations", "converged"],
        formats={2: "d", 3: "d", 4: ".4f", 5: "d"},
    )
    for c in r.calibrated.values():
        i = c.identification
        t.add_row(
            c.method,
            c.identifier,
            int(i.n_parameters),
            int(i.rank),
            i.residual_rms_m * 1e3,
            int(i.iterations),
            bool(i.converged),
        )
    rep.table(t)
    rep.paragraph("Identifiability: " + res["identification"]["statement"])
    if r.truth_fit is not None:
        rep.paragraph(
            f"D-H model floor: the best D-H fit (default identifier) of the true robot without "
            f"gravity and noise leaves {r.truth_fit.residual_rms_m * 1e6:.3g} um RMS over the "
            f"workspace ({r.truth_fit.residuals.shape[0]} random poses): the geometric errors are "
            "all expressible; what calibration cannot absorb here is gravity sag and noise."
        )

    rep.heading("The paper's headline: 60 corrected positions (delta_1 vs delta_2)")
    hd = res["headline"]
    t = Table(
        "Mean position error after calibration, 60 compensated calibration targets",
        [
            "method",
            "identifier",
            "tracker mean / mm",
            "true mean / mm",
            "vs axis_rotation (tracker) / %",
            "vs axis_rotation (true) / %",
        ],
        formats={2: ".4f", 3: ".4f", 4: "+.1f", 5: "+.1f"},
    )
    t.add_row("paper: [19] (delta_1)", "paper", PAPER["delta_1_mm"], None, None, None)
    t.add_row(
        "paper: characteristic line (delta_2)",
        "paper",
        PAPER["delta_2_mm"],
        None,
        PAPER["improvement_percent"],
        None,
    )
    un = res["calibration"]["uncalibrated"]
    t.add_row(
        "uncalibrated (nominal model)",
        "-",
        un["mean_error_mm"],
        un["true_mean_error_mm"],
        None,
        None,
    )
    for m in ALL_METHODS:
        for ident_name, s in res["methods"][m]["identifiers"].items():
            t.add_row(
                m,
                ident_name,
                s["mean_error_mm"],
                s["true_mean_error_mm"],
                s["improvement_vs_axis_rotation_percent"],
                s["true_improvement_vs_axis_rotation_percent"],
            )
    t.notes.append(
        "improvement = (delta_axis_rotation - delta) / delta_axis_rotation, same identifier; "
        "'tracker' = measured and carried into the base frame by the method's own registration "
        "(the paper's quantity); 'true' = simulator truth in the true base frame"
    )
    rep.table(t)
    rep.paragraph(
        f"delta_1 (method [19]) = {_f(hd['delta_1_mm'], '.4f')} mm, delta_2 (characteristic line) "
        f"= {_f(hd['delta_2_mm'], '.4f')} mm: {_f(hd['improvement_percent'], '+.1f')} % "
        f"(paper: {PAPER['delta_1_mm']} -> {PAPER['delta_2_mm']} mm, "
        f"{PAPER['improvement_percent']} %). By the simulator's truth: "
        f"{_f(hd['true_delta_1_mm'], '.4f')} -> {_f(hd['true_delta_2_mm'], '.4f')} mm, "
        f"{_f(hd['true_improvement_percent'], '+.1f')} %."
    )

    rep.heading("Regions (the paper's Table 3)")
    ng = r.no_gravity is not None
    t = Table(
        f"Position error RMS per region, {config.n_test} test points each: characteristic-line "
        "registration and the paper's identifier, as in Table 3",
        [
            "region",
            "centre / mm",
            "paper / mm",
            "tracker / mm",
            "true / mm",
            "uncal. tracker / mm",
            "uncal. true / mm",
            "no gravity, tracker / mm",
            "gravity sag / mm",
        ],
        formats={2: ".3f", 3: ".4f", 4: ".4f", 5: ".4f", 6: ".4f", 7: ".4f", 8: ".3f"},
    )
    for name, g in res["regions"].items():
        c = g["centre_mm"]
        t.add_row(
            name,
            f"({c[0]:.0f}, {c[1]:.0f}, {c[2]:.0f})",
            g["paper_rms_mm"],
            g["rms_mm"],
            g["true_rms_mm"],
            g["uncalibrated_rms_mm"],
            g["uncalibrated_true_rms_mm"],
            g["no_gravity_rms_mm"][PRIMARY] if ng else None,
            g["gravity_sag_mean_mm"],
        )
    t.notes.append(
        "tracker: measured and carried into the base frame by the registration; true: simulator "
        "truth in the true base frame; no gravity: the same robot, poses and seed with gravity "
        "deflection off; gravity sag: mean displacement of the reflector that joint deflection "
        "alone causes at the region's test poses"
    )
    rep.table(t)
    for kind, label in (("rms_mm", "as the tracker sees it"), ("true_rms_mm", "true")):
        t2 = Table(
            f"RMS per region and method, {label} (mm)",
            ["method", "identifier", *res["regions"].keys()],
            formats={i + 2: ".4f" for i in range(len(res["regions"]))},
        )
        t2.add_row(
            "uncalibrated",
            "-",
            *[g["models"]["uncalibrated"][kind] for g in res["regions"].values()],
        )
        for key, c in r.calibrated.items():
            t2.add_row(
                c.method, c.identifier, *[g["models"][key][kind] for g in res["regions"].values()]
            )
        rep.table(t2)
    rep.heading("What the simulation shows")
    rep.paragraph(_verdict(res))
    return rep


def _verdict(res: dict[str, Any]) -> str:
    """The paragraph saying what this run shows, built from its own numbers only."""
    hd = res["headline"]
    meth = res["methods"]
    regs = res["regions"]
    cube_methods = [m for m in METHODS if m in meth]
    parts = []
    d1, d2, imp = hd["delta_1_mm"], hd["delta_2_mm"], hd["improvement_percent"]
    t1, t2, timp = hd["true_delta_1_mm"], hd["true_delta_2_mm"], hd["true_improvement_percent"]
    un = res["calibration"]["uncalibrated"]
    worst = max(
        (
            e["identifiers"][i]["true_mean_error_mm"]
            for e in meth.values()
            for i in e["identifiers"]
        ),
        default=0.0,
    )
    if un["true_mean_error_mm"] < 1e-3:
        return (
            f"The robot has no geometric error and no sag here (uncalibrated true mean error "
            f"{un['true_mean_error_mm'] * 1e3:.3g} um): every registration and identifier "
            f"reaches the targets to {worst * 1e3:.3g} um or better, so there is nothing to "
            "compare; switch the error sources on to see the methods differ."
        )
    imp = 0.0 if imp is None else imp
    timp = 0.0 if timp is None else timp
    winner = "the characteristic line" if imp > 0 else "method [19]"
    parts.append(
        f"Headline: as the tracker sees the 60 corrected positions, delta_1 (method [19]) = "
        f"{d1:.4f} mm and delta_2 (characteristic line) = {d2:.4f} mm, so {winner} wins "
        f"({imp:+.1f} % for the characteristic line; the paper: +{PAPER['improvement_percent']} %"
        f"). By the simulator's truth in the true base frame: {t1:.4f} vs {t2:.4f} mm "
        f"({timp:+.1f} %)."
    )
    rot = [meth[m]["registration"]["true_rotation_error_arcsec"] for m in cube_methods]
    tra = [meth[m]["registration"]["true_translation_error_mm"] for m in cube_methods]
    ax = meth[AXIS_METHOD]["registration"]
    d2s = [meth[m]["identifiers"]["paper"]["mean_error_mm"] for m in cube_methods]
    g = res.get("gauge", {})
    parts.append(
        f"Why: every cube registration is fitted to the nominal positions of the uncalibrated "
        f"robot (its true mean error at the calibration poses is "
        f"{un['true_mean_error_mm']:.3f} mm), so it takes up the rigid-body part of the "
        f"robot's own error: true registration errors {min(rot):.0f} to {max(rot):.0f} arcsec "
        f"and {min(tra):.3f} to {max(tra):.3f} mm. The 27 parameters with the base held can "
        "mimic that tilt and offset only locally, which leaves the corrected positions at "
        f"{min(d2s):.4f} to {max(d2s):.4f} mm (tracker) for the six cube methods: which "
        "point-set method is used matters little, where its points come from matters a lot. "
        f"Method [19] ({ax['true_rotation_error_arcsec']:.0f} arcsec, "
        f"{ax['true_translation_error_mm']:.3f} mm) uses the robot's measured axes; what it "
        "takes from the data sheet, d1 and the zero of joint 1, is a rotation about and a shift "
        "along axis 1 that theta1 and d1 absorb exactly, so nothing is frozen into the other "
        "link parameters."
        + (
            f" Those two stay in the true base frame, unobservable from positions: the true "
            f"joint-1 zero offset is {g['theta1_offset_arcsec']:.1f} arcsec and d1 is off by "
            f"{g['d1_error_mm']:.3f} mm, {g['error_at_O_mm']:.3f} mm at the centre of O, which "
            "is most of method [19]'s and the simultaneous estimate's true error."
            if g
            else ""
        )
    )
    sim = meth[SIMULTANEOUS]
    parts.append(
        f"The simultaneous base-and-kinematics estimate needs no registration at all and "
        f"reaches {sim['mean_error_mm']:.4f} mm (tracker), {sim['true_mean_error_mm']:.4f} mm "
        "(truth)."
    )
    names = [k for k in regs if k != "O"]
    if names:
        shares = {}
        for key, label in (
            (PRIMARY, "the paper's pipeline"),
            (f"{SIMULTANEOUS}/default", "the simultaneous estimate"),
        ):
            o = regs["O"]["models"][key]["rms_mm"]
            out = [regs[k]["models"][key]["rms_mm"] for k in names]
            grow = float(np.mean(out) - o)
            text = (
                f"Regions, {label} (tracker): {o:.4f} mm RMS in O, {min(out):.4f} to "
                f"{max(out):.4f} mm outside (mean {np.mean(out):.4f} mm, {grow:+.4f} mm)"
            )
            if regs["O"].get("no_gravity_rms_mm"):
                o0 = regs["O"]["no_gravity_rms_mm"][key]
                out0 = [regs[k]["no_gravity_rms_mm"][key] for k in names]
                grow0 = float(np.mean(out0) - o0)
                shares[label] = (grow - grow0) / grow if grow > 0 else None
                text += (
                    f"; the same without gravity: {o0:.4f} mm in O, {np.mean(out0):.4f} mm "
                    f"outside ({grow0:+.4f} mm)"
                )
            parts.append(text + ".")
        sag = [regs[k]["gravity_sag_mean_mm"] for k in regs]
        if max(sag) < 1e-6:
            text = (
                "The paper: 0.200 mm in O, 0.271 to 0.360 mm outside (+0.123 mm). Gravity "
                "deflection is off in this run: the growth away from O is a model fitted in a "
                "200 mm ball extrapolated to the whole arm (for the paper's pipeline including "
                "the registration error frozen into its link parameters)."
            )
        else:
            text = (
                "The paper: 0.200 mm in O, 0.271 to 0.360 mm outside (+0.123 mm). Gravity sag "
                f"moves the reflector by {min(sag):.3f} to {max(sag):.3f} mm at the test poses, "
                "differently in every region: a D-H model identified in O absorbs O's sag "
                "pattern into its parameters and that pattern is wrong elsewhere."
            )
        if shares and all(v is not None for v in shares.values()):
            gl = "; ".join(
                f"for {label} gravity accounts for {100 * v:.0f} % of the growth away from O"
                for label, v in shares.items()
            )
            text += (
                f" {gl[0].upper()}{gl[1:]}. The rest of the paper's pipeline's growth is the "
                "registration error frozen into its link parameters, which they mimic only "
                "inside O."
            )
        parts.append(text)
    parts.append(
        "Why this differs from the paper: the paper does not say how its method [19] sweeps "
        "were measured; in the virtual cell the tracker follows them with micrometre noise and "
        "the joint axes are circles up to the sag, so nothing but d1 and the joint-1 zero "
        "enters [19]'s transform. A cube registration on the other hand inherits the "
        f"uncalibrated robot's error, which in this cell ({un['true_mean_error_mm']:.2f} mm "
        "mean) may well be larger than the paper's robot had."
    )
    return " ".join(parts)


# ----------------------------------------------------------------------------- recording
def write_recording(
    path: Path, config: RegionalConfig, r: RegionalRun, extras: dict[str, Any]
) -> Path:
    """The ``.rrd`` with its default blueprint (see :func:`blueprint`)."""
    import rerun as rr

    from scenarios import recording as srec

    rec = srec.open_recording(
        SCENARIO, config.seed, path, blueprint=blueprint(config), viewer=config.viewer
    )
    try:
        _log_recording(rec, rr, srec, config, r, extras)
    finally:
        srec.close_recording(rec)
    return path


def blueprint(config: RegionalConfig) -> Any:
    """Default layout: 3-D cell | plots (cost, corrections, region RMS) | report.

    The 3-D view looks at the work cell from the front right; the true-error arrows are logged
    but hidden (tick them on in the blueprint panel), the tracker-seen ones are shown.
    """
    import rerun.blueprint as rrb

    hidden = {
        f"world/tests/{name}/true_errors": rrb.EntityBehavior(visible=False)
        for name in config.regions
    }
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(
                origin="world",
                name=f"Cell: regions coloured by RMS (tracker), errors x{config.arrow_magnify:g}",
                eye_controls=rrb.EyeControls3D(
                    position=[3.4, -0.9, 3.1], look_target=[0.6, 0.0, 0.6], eye_up=[0, 0, 1]
                ),
                overrides=hidden,
            ),
            rrb.Vertical(
                rrb.Horizontal(
                    rrb.BarChartView(
                        origin="plots/cost/paper",
                        name="Cost per iteration, paper identifier (log10 m^2)",
                    ),
                    rrb.BarChartView(
                        origin="plots/cost/default",
                        name="Cost per iteration, default identifier (log10 chi^2/2)",
                    ),
                ),
                rrb.BarChartView(
                    origin="corrections/identified",
                    name="Identified - nominal, default identifier (um; angles urad)",
                ),
                rrb.BarChartView(
                    origin="corrections/true",
                    name="True - nominal, simulator's D-H equivalent (um; angles urad)",
                ),
                rrb.BarChartView(
                    origin="plots/region_rms",
                    name="RMS per region " + ", ".join(config.regions) + " (mm, tracker)",
                ),
            ),
            rrb.TextDocumentView(origin="report", name="Report"),
            column_shares=[3, 2, 2],
        ),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(state="collapsed"),
    )


def _rms_color(value: float, vmax: float) -> list[int]:
    from scenarios.recording import magnitude_colors

    c = magnitude_colors(np.array([value]), vmax)[0]
    return [int(c[0]), int(c[1]), int(c[2]), 60]


def _log_recording(
    rec: Any, rr: Any, srec: Any, config: RegionalConfig, r: RegionalRun, extras: dict[str, Any]
) -> None:
    cell = r.cell
    T_wb = cell.T_world_base
    R_wb = T_wb[:3, :3]
    rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    srec.log_frame(rec, "world/base", T_wb, axis_length=0.25)
    srec.log_frame(rec, "world/tracker", cell.tracker.T_world_tracker, axis_length=0.2)
    paths = srec.log_robot_shapes(rec, cell.robot.model, cell.robot.robot_body_ids)
    # regions: translucent spheres coloured by the tracker-seen RMS of the primary model
    stats = {name: per[PRIMARY].stats() for name, per in r.regions.items()}
    vmax = max(max(s["rms_mm"] for s in stats.values()), 1e-6)
    for name, st in stats.items():
        reg = poses_mod.REGIONS[name]
        rec.log(
            f"world/regions/{name}",
            rr.Ellipsoids3D(
                centers=[tf.apply(T_wb, reg.centre_m)],
                half_sizes=[[reg.radius_m] * 3],
                colors=[_rms_color(st["rms_mm"], vmax)],
                labels=[f"{name} {st['rms_mm']:.3f} mm"],
                fill_mode="solid",
                show_labels=True,
            ),
            static=True,
        )
    cal = r.calibration
    srec.log_points(
        rec,
        "world/calibration/targets",
        tf.apply(T_wb, cal.positions),
        color=srec.PALETTE["nominal"],
        radius=0.005,
    )
    # test points and their errors, magnified: as the tracker sees them (shown) and the truth
    for name, per in r.regions.items():
        ev = per[PRIMARY]
        tgt = r.tests[name].positions
        origins = tf.apply(T_wb, tgt)
        srec.log_points(
            rec, f"world/tests/{name}/targets", origins, color=(220, 220, 220), radius=0.003
        )
        for entity, reached_base in (("errors", ev.measured_base), ("true_errors", ev.truth_base)):
            srec.log_arrows(
                rec,
                f"world/tests/{name}/{entity}",
                origins,
                (reached_base - tgt) @ R_wb.T,
                magnify=config.arrow_magnify,
                vmax=vmax * 1e-3,
                radius=0.0025,
            )
    rec.log(
        "plots/region_rms",
        rr.BarChart([s["rms_mm"] for s in stats.values()], color=[40, 200, 90]),
        static=True,
    )
    # cost per iteration (bars: one per accepted iteration, log10 of the cost)
    for ident_name, color in (("paper", [70, 130, 255]), ("default", [255, 140, 0])):
        ident = r.calibrated[f"characteristic_line/{ident_name}"].identification
        cost = np.log10(np.maximum(np.asarray(ident.cost_history, dtype=np.float64), 1e-300))
        rec.log(f"plots/cost/{ident_name}", rr.BarChart(cost, color=color), static=True)
    # parameter corrections
    ident = r.calibrated["characteristic_line/default"].identification
    names = list(ident.parameter_names)
    scale = 1e6  # m -> um, rad -> urad
    rec.log(
        "corrections/identified",
        rr.BarChart(
            (np.asarray(ident.values) - np.asarray(ident.initial_values)) * scale,
            color=[255, 140, 0],
        ),
        static=True,
    )
    if r.truth_fit is not None:
        tv = dict(
            zip(
                r.truth_fit.parameter_names,
                np.asarray(r.truth_fit.values) - np.asarray(r.truth_fit.initial_values),
                strict=True,
            )
        )
        rec.log(
            "corrections/true",
            rr.BarChart(np.array([tv.get(n, np.nan) for n in names]) * scale, color=[40, 200, 90]),
            static=True,
        )
    srec.log_markdown(
        rec,
        "report",
        r.report.markdown()
        + "\n\n**Parameter order of the bar charts** (lengths in um, angles in urad): "
        + ", ".join(f"{i}: {n}" for i, n in enumerate(names))
        + "\n",
    )
    # robot through the poses on the 'pose' timeline: calibration, then each region's tests
    k = 0
    seq: list[tuple[str, Array]] = [("calibration", cal.q)]
    seq += [(name, r.regions[name][PRIMARY].q) for name in r.regions]
    head = cell.tracker.head_position
    for _label, qs in seq:
        for q in qs:
            rec.set_time("pose", sequence=k)
            cell.robot.set_configuration(q)
            srec.log_body_poses(rec, cell.robot.data, paths)
            smr = cell.robot.target_positions(q, frame="world")["smr"]
            rec.log(
                "world/beam",
                rr.LineStrips3D([[head, smr]], colors=[srec.PALETTE["beam"]], radii=[0.002]),
            )
            k += 1
    rec.reset_time()


# ----------------------------------------------------------------------------- command line
def build_parser() -> argparse.ArgumentParser:
    """The command line (common scenario flags plus this scenario's)."""
    from scenarios import cli

    parser = cli.scenario_parser(
        "python -m scenarios.regional_accuracy",
        "Calibrate the virtual KR 5 arc with 60 poses in region O after registering its base "
        "to the laser tracker with every method (the cube scenario's, method [19] by axis "
        "rotation, and a simultaneous base+kinematics estimate); compensate; measure accuracy "
        "in regions O..O5 beside the paper's Table 3 and its 45.8 % headline.",
        default_out=f"out/{SCENARIO}/",
        epilog="outputs in --out: results.json, report.md, calibration_dataset.csv, "
        "calibration_dataset_base.csv, identified_model.json, identified_model_paper.json, "
        "regional_accuracy.rrd",
    )
    g = parser.add_argument_group("regional accuracy")
    g.add_argument(
        "--n-calibration",
        type=cli.positive_int,
        default=60,
        help="calibration poses in O (default 60)",
    )
    g.add_argument(
        "--n-test", type=cli.positive_int, default=60, help="test poses per region (default 60)"
    )
    g.add_argument(
        "--candidates",
        type=cli.positive_int,
        default=240,
        help="feasible candidates the pose planner chooses from (default 240)",
    )
    g.add_argument(
        "--random-poses",
        action="store_true",
        help="random calibration poses instead of the D-optimal planner",
    )
    g.add_argument(
        "--regions",
        nargs="+",
        choices=list(poses_mod.REGIONS),
        default=list(poses_mod.REGIONS),
        help="regions to evaluate (O is always included)",
    )
    g.add_argument(
        "--dh-expressible",
        action="store_true",
        help="draw only D-H-expressible robot errors (a D-H model can then be exact)",
    )
    g.add_argument(
        "--sweep-span",
        type=float,
        default=40.0,
        help="method [19]: degrees swept per axis (default 40)",
    )
    g.add_argument("--sweep-axis3", action="store_true", help="method [19]: also sweep axis 3")
    g.add_argument("--no-recording", action="store_true", help="do not write the .rrd recording")
    g.add_argument("--quiet", action="store_true", help="do not print the report")
    return parser


def config_from_args(args: argparse.Namespace) -> RegionalConfig:
    """The :class:`RegionalConfig` the parsed flags describe."""
    import dataclasses

    from scenarios import cli

    cell_cfg = cli.cell_config_from_args(args)
    if args.dh_expressible:
        cell_cfg = cell_cfg.with_(
            perturbation=dataclasses.replace(cell_cfg.perturbation, dh_expressible_only=True)
        )
    return RegionalConfig(
        seed=args.seed,
        cell=cell_cfg,
        repeats=args.repeats,
        n_calibration=args.n_calibration,
        n_candidates=max(args.candidates, args.n_calibration),
        planner=not args.random_poses,
        n_test=args.n_test,
        regions=tuple(args.regions),
        sweep_span_deg=args.sweep_span,
        sweep_axes=(1, 2, 3) if args.sweep_axis3 else (1, 2),
        out_dir=args.out,
        json_path=args.json,
        recording=not args.no_recording,
        recording_path=Path(args.save) if getattr(args, "save", None) else None,
        viewer=cli.viewer_from_args(args),
        quiet=args.quiet,
    )


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry point; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        config = config_from_args(args)
        run(config)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if getattr(args, "serve", False):
        import rerun as rr

        rr.script_teardown(args)  # keeps the --serve web viewer up until interrupted
    return 0


if __name__ == "__main__":
    sys.exit(main())
