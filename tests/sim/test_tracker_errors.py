"""The tracker's systematic/random/drift error model (sim.tracker.TrackerErrorModel)."""

import dataclasses

import numpy as np
import pytest
from scipy import stats

from calib import transforms as tf
from calib.ik import solve
from calib.uncertainty import mahalanobis_squared
from models.kr5_arc import SMR_OFFSET
from sim import tracker as terr
from sim.robot import Perturbation, PerturbationConfig, SimRobot
from sim.tracker import LaserTracker, TrackerConfig

PTS = np.array([[0.9, 0.0, 0.8], [1.1, 0.2, 1.0], [1.0, 0.1, 0.9], [0.75, 0.0, 1.0]])
STATIONS = 400
# drift off: it is unknown to the user and in no covariance
MODEL = terr.TrackerErrorModel()
CONFIG = TrackerConfig(errors=MODEL, drift_range_ppm_per_hour=0.0, drift_azimuth_urad_per_hour=0.0)


def _facing(p, target):
    z = target - p
    z /= np.linalg.norm(z)
    x = np.cross([0, 0, 1.0], z)
    x /= np.linalg.norm(x)
    return np.stack([x, np.cross(z, x), z], 1)


@pytest.fixture(scope="module")
def setup():
    trk = LaserTracker(CONFIG)
    pert = Perturbation.draw(PerturbationConfig(), np.random.default_rng(7))
    robot = SimRobot(pert)
    r = np.stack([_facing(p, trk.head_position) for p in PTS])
    q = solve(robot.nominal, PTS, SMR_OFFSET, orientations=r).q
    truth = tf.apply(trk.T_tracker_world, robot.target_positions(q)["smr"])
    return robot, trk, q, truth


def _stations(setup, repeats, n=STATIONS):
    """Mean errors ``(n, P, 3)`` of ``n`` stations (new systematic draw each) and a result."""
    robot, trk, q, truth = setup
    errs, seeds = [], np.random.SeedSequence(2024).spawn(2 * n)
    for k in range(n):
        station = LaserTracker(CONFIG, trk.T_world_tracker, rng=np.random.default_rng(seeds[k]))
        m = station.measure(robot, q, np.random.default_rng(seeds[n + k]), repeats=repeats)
        errs.append(m.points - truth)
    return np.stack(errs), m


def _nees_band(d2, dof=3, alpha=1e-3):
    """Mean NEES of ``d2`` against its two-sided chi-square band (independent draws)."""
    k = d2.size
    lo, hi = stats.chi2.ppf([alpha / 2, 1 - alpha / 2], dof * k) / k
    return float(np.mean(d2)), lo, hi


def test_coverage_single_readings_over_stations(setup):
    """Over stations, single-reading errors follow the reported total covariance (NEES)."""
    errs, m = _stations(setup, repeats=1)
    assert m.cov_random is not None and m.cov_systematic is not None
    np.testing.assert_allclose(m.cov, m.cov_random + m.cov_systematic)
    for i in range(len(PTS)):  # points of one station are correlated: test each point alone
        d2 = mahalanobis_squared(errs[:, i], m.cov[i])
        mean, lo, hi = _nees_band(d2)
        assert lo < mean < hi, (i, mean, lo, hi)
        assert stats.kstest(d2, stats.chi2(3).cdf).pvalue > 1e-3
        # and they are wider than the random part alone says (the systematic part is real)
        assert np.mean(mahalanobis_squared(errs[:, i], m.cov_random[i])) > 3.0 * 3


def test_repeat_average_converges_to_station_bias(setup):
    """Averaging many repeats leaves each station's bias; its spread is the systematic part."""
    robot, trk, q, truth = setup
    errs, m = _stations(setup, repeats=400, n=200)
    # the random part of 400 repeats is negligible against the systematic part
    tr_rand = np.trace(m.cov_random, axis1=1, axis2=2)
    assert np.all(tr_rand < 0.01 * np.trace(m.cov_systematic, axis1=1, axis2=2))
    for i in range(len(PTS)):
        d2 = mahalanobis_squared(errs[:, i], m.cov_systematic[i] + m.cov_random[i])
        mean, lo, hi = _nees_band(d2)
        assert lo < mean < hi, (i, mean, lo, hi)
    # within one station the average converges to truth + J theta, not to the truth
    station = LaserTracker(CONFIG, trk.T_world_tracker, rng=np.random.default_rng(5))
    bias = np.einsum("nik,k->ni", terr.systematic_jacobian(truth), station.systematic_parameters)
    for repeats, rng_seed in ((20, 1), (2000, 2)):
        mr = station.measure(robot, q, np.random.default_rng(rng_seed), repeats=repeats)
        resid = mr.points - truth - bias
        d2 = mahalanobis_squared(resid, mr.cov_random)
        assert np.all(d2 < stats.chi2.ppf(1 - 1e-4, 3)), d2
    assert np.all(np.linalg.norm(bias, axis=1) > 1e-7)


def test_budget_near_half_mpe_mostly_systematic(setup):
    """At the cube (about 2 m) the total matches half the MPE; most of it is systematic."""
    _, trk, _, truth = setup
    r = np.linalg.norm(truth, axis=1)
    c_sys = trk.systematic_covariance_at(truth)
    c_rand = trk.random_covariance_at(truth, 1)
    c_sys_tr = np.trace(c_sys, axis1=1, axis2=2)
    assert np.all(c_sys_tr > 3.0 * np.trace(c_rand, axis1=1, axis2=2))
    half_mpe = np.sqrt(CONFIG.sigma_range(r) ** 2 + 2 * CONFIG.sigma_transverse(r) ** 2)
    total = np.sqrt(c_sys_tr + np.trace(c_rand, axis1=1, axis2=2))
    np.testing.assert_allclose(total, half_mpe, rtol=0.05)


def test_jacobian_matches_the_nonlinear_errors(setup):
    """First-order J theta equals the exact spherical error (what the covariance rests on)."""
    robot, trk, q, truth = setup
    m = trk.measure(robot, q, None, repeats=1, noise=False)
    lin = np.einsum("nik,k->ni", terr.systematic_jacobian(truth), trk.systematic_parameters)
    assert np.abs(m.points - truth - lin).max() < 1e-9
    assert np.linalg.norm(lin, axis=1).max() > 1e-6


def test_drift_grows_with_reading_time(setup):
    robot, trk, q, truth = setup
    cfg = dataclasses.replace(CONFIG, drift_range_ppm_per_hour=5.0)
    station = LaserTracker(cfg, trk.T_world_tracker)
    early = station.measure(robot, q, None, repeats=1, noise=False)
    late = station.measure(robot, q, None, repeats=1, noise=False, start_time_s=3600.0)
    dr = np.linalg.norm(late.points, axis=1) - np.linalg.norm(early.points, axis=1)
    np.testing.assert_allclose(dr, 5e-6 * np.linalg.norm(truth, axis=1), rtol=1e-3)


def test_same_seed_same_station_and_off_by_default():
    assert TrackerConfig().errors is None and LaserTracker().systematic_parameters is None
    a = LaserTracker(CONFIG, rng=np.random.default_rng(3)).systematic_parameters
    b = LaserTracker(CONFIG, rng=np.random.default_rng(3)).systematic_parameters
    assert np.array_equal(a, b)
    with pytest.raises(ValueError, match="random_fraction"):
        terr.TrackerErrorModel(random_fraction=0.0)
