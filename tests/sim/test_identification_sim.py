"""Identification against the simulated physical robot (MuJoCo ground truth)."""

from __future__ import annotations

import numpy as np
import pytest

from calib.identifiability import full_jacobian, full_parameter_names
from calib.identification import identify, parameter_values
from calib.io.dataset import Dataset
from calib.validation import prediction_errors
from models.kr5_arc import JOINT_LIMITS, SMR_OFFSET
from sim.robot import Perturbation, PerturbationConfig, SimRobot

LO, HI = JOINT_LIMITS.T
TRACKER_POS = np.array([2.6, 0.8, 0.9])


def poses(rng, n, spread=(0.15, 0.85)):
    return LO + (HI - LO) * rng.uniform(*spread, size=(n, 6))


def tracker_cov(points, sigma_los=7.5e-6, sigma_across=15e-6):
    u = points - TRACKER_POS
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    uu = u[:, :, None] * u[:, None, :]
    return sigma_across**2 * (np.eye(3) - uu) + sigma_los**2 * uu


def smr(robot, q):
    return robot.target_positions(q, frame="base")["smr"]


def _robot(seed, *, gravity=False, dh_only=False):
    cfg = PerturbationConfig(dh_expressible_only=dh_only)
    return SimRobot(Perturbation.draw(cfg, np.random.default_rng(seed)), gravity=gravity)


@pytest.fixture(scope="module")
def full_robot():
    return _robot(31)


def test_full_6dof_noise_free_error_falls_by_95_percent(full_robot):
    rng = np.random.default_rng(1)
    q, q_held = poses(rng, 60), poses(rng, 300, spread=(0.05, 0.95))
    ds = Dataset(q=q, points=smr(full_robot, q), target_offset=SMR_OFFSET)
    truth_held = smr(full_robot, q_held)
    nominal = full_robot.nominal
    before = prediction_errors(nominal.point(q_held, SMR_OFFSET), truth_held)
    default = identify(ds, nominal)
    paper = identify(ds, nominal, "paper")
    after = prediction_errors(default.predict(q_held), truth_held)
    after_paper = prediction_errors(paper.predict(q_held), truth_held)
    print(
        f"\nfull 6-DOF, noise-free: nominal {before.rms_mm:.4f} mm, default "
        f"{after.rms_mm * 1e6:.4f} nm, paper {after_paper.rms_mm * 1e3:.4f} um held-out RMS"
    )
    assert default.converged
    assert after.rms_mm <= 0.05 * before.rms_mm
    assert after.rms_mm <= after_paper.rms_mm + 1e-9


def test_dh_expressible_sim_robot_below_1um(full_robot):
    robot = _robot(32, dh_only=True)
    rng = np.random.default_rng(2)
    q, q_held = poses(rng, 60), poses(rng, 300, spread=(0.0, 1.0))
    ds = Dataset(q=q, points=smr(robot, q), target_offset=SMR_OFFSET)
    res = identify(ds, robot.nominal)
    err = prediction_errors(res.predict(q_held), smr(robot, q_held))
    assert res.converged and err.rms_mm < 1e-3  # < 1 um anywhere in the range
    # Identifiable combinations equal the truth: in the paper's (the truth's own) D-H
    # parameterisation the parameter error has no first-order effect on any measurement.
    truth = robot.perturbation.true_dh_model(robot.nominal)
    toff = robot.perturbation.true_target_offset(SMR_OFFSET)
    np.testing.assert_allclose(truth.point(q, toff), ds.points, atol=1e-9)
    paper = identify(ds, robot.nominal, "paper")
    e = paper.values - parameter_values(truth, toff, paper.parameter_names)
    names = full_parameter_names(truth)
    j = full_jacobian(truth, q_held, toff)[:, :, [names.index(n) for n in paper.parameter_names]]
    e_nom = parameter_values(robot.nominal, SMR_OFFSET, paper.parameter_names) - (
        parameter_values(truth, toff, paper.parameter_names)
    )
    assert np.max(np.abs(j @ e)) < 1e-6 < 1e-3 * np.max(np.abs(j @ e_nom))


def test_tracker_noise_paper_vs_default_on_physical_robot(full_robot):
    """Side by side with tracker noise: the default is never worse on held-out poses."""
    ratios = []
    for seed in range(5):
        rng = np.random.default_rng([5, seed])
        q, q_held = poses(rng, 60), poses(rng, 200)
        clean = smr(full_robot, q)
        cov = tracker_cov(clean)
        y = clean + np.einsum("nij,nj->ni", np.linalg.cholesky(cov), rng.normal(size=(60, 3)))
        ds = Dataset(q=q, points=y, cov=cov, target_offset=SMR_OFFSET)
        truth_held = smr(full_robot, q_held)
        d = prediction_errors(identify(ds, full_robot.nominal).predict(q_held), truth_held)
        p = prediction_errors(identify(ds, full_robot.nominal, "paper").predict(q_held), truth_held)
        ratios.append(d.rms_mm / p.rms_mm)
    print("\ndefault/paper held-out RMS (tracker noise, 6-DOF robot):", np.round(ratios, 3))
    assert max(ratios) <= 1.0


def test_gravity_residual_floor_reported():
    robot = _robot(31, gravity=True)
    rng = np.random.default_rng(3)
    q, q_held = poses(rng, 60), poses(rng, 200)
    ds = Dataset(q=q, points=smr(robot, q), target_offset=SMR_OFFSET)
    res = identify(ds, robot.nominal)
    truth_held = smr(robot, q_held)
    before = prediction_errors(robot.nominal.point(q_held, SMR_OFFSET), truth_held)
    after = prediction_errors(res.predict(q_held), truth_held)
    print(
        f"\ngravity on, noise-free: nominal {before.rms_mm:.4f} mm; geometric model leaves "
        f"{after.rms_mm * 1e3:.2f} um RMS held-out ({after.max_mm * 1e3:.2f} um max), fit "
        f"residual {res.residual_rms_m * 1e6:.2f} um RMS"
    )
    # A pure geometric model cannot absorb configuration-dependent sag: a floor well above
    # the noise-free geometric fit (< 1 nm) remains, yet far below the nominal error.
    assert res.converged
    assert after.rms_mm > 1e-4
    assert after.rms_mm < 0.5 * before.rms_mm


def test_benchmark_quick_run_side_by_side():
    from scenarios.benchmarks.identification import run

    out = run(quick=True)
    rows = {r["method"]: r for r in out["side_by_side"]}
    assert rows["paper"]["rank"] == 22 and rows["paper"]["n_candidates"] == 27
    assert rows["default"]["held_out_rms_mm"] <= rows["paper"]["held_out_rms_mm"]
    assert rows["default"]["held_out_rms_mm"] < 0.05 * rows["default"]["nominal_held_out_rms_mm"]
    assert set(out["timings_ms"]) == {"paper", "default", "scipy_lm_fd_27", "scipy_lm_fd_23"}
    assert all(t["median"] > 0 for t in out["timings_ms"].values())
