"""The camera rig's non-rigid systematic errors (sim.camera.CameraErrorModel), surround layout."""

import numpy as np
import pytest
from scipy import stats

from calib import transforms as tf
from calib.uncertainty import mahalanobis_squared
from sim.camera import (
    CameraErrorModel,
    CameraRig,
    CameraRigConfig,
    RigCalibrationErrorModel,
)
from sim.rig_layouts import (
    LEGACY_LAYOUT,
    RIG_LAYOUTS,
)
from sim.tracker import TrackerConfig, TrackerErrorModel
from tests.sim import cube_cell

PHOTO = ("photo_0", "photo_1", "photo_2", "photo_3")
SEEDS = range(10)
TRACKER = TrackerConfig(errors=TrackerErrorModel())
#: The first layout, on which the error sizes were first set; cube_cell orients the tool to the
#: mean of the sensors, that layout's rule (the default layout: tests/scenarios/test_rig_layout).
RIG = CameraRigConfig.with_layout(LEGACY_LAYOUT, systematic_errors=CameraErrorModel())


def test_cube_residual_ratio_camera_to_tracker_3_to_15():
    """Both sensors' realistic errors on: the camera's cube residual is 3-15x the tracker's.

    The paper's Table 2: 0.39 mm (photogrammetry) against 0.074 mm (tracker), ratio 5; its
    text says "about 10 times". Both residuals hold the robot's own error (about 0.1 mm).
    """
    ratios = []
    for seed in SEEDS:
        c = cube_cell.build(seed, TRACKER, RIG)
        nominal = c.robot.nominal_target_positions(c.q)
        rng = np.random.default_rng(seed)
        m_t = c.tracker.measure(c.robot, c.q, rng, repeats=2)
        cams = c.rig.measure(c.robot, c.q, rng, repeats=2, targets=PHOTO)
        target = cube_cell.best_camera_target(cams)
        assert m_t.n_valid == 80 and cams[target].n_valid >= 70
        ratios.append(
            cube_cell.residual_rms(nominal[target], cams[target])
            / cube_cell.residual_rms(nominal["smr"], m_t)
        )
    assert 3.0 < min(ratios) and max(ratios) < 15.0, np.round(ratios, 2)


def test_surround_layout_three_cameras_on_every_target():
    """With the 12-camera layout every fixture target is seen by >= 3 cameras at most poses."""
    config = CameraRigConfig.with_layout("surround")
    assert config.n_cameras == len(RIG_LAYOUTS["surround"][0]) == 12
    for seed in (0, 1, 2):
        c = cube_cell.build(seed, TrackerConfig(), config)
        for target in PHOTO:
            mask, _, _ = c.rig.visibility(c.robot, c.q, target)
            share = float(np.mean(mask.sum(axis=1) >= 3))
            assert share >= 0.9, (seed, target, share)
    # the first layout is kept: cameras 2 and 3 never see photo_2
    c = cube_cell.build(0, TrackerConfig(), CameraRigConfig.with_layout(LEGACY_LAYOUT))
    mask, _, _ = c.rig.visibility(c.robot, c.q, "photo_2")
    assert not mask[:, 2:].any() and CameraRigConfig().azimuths_deg == RIG_LAYOUTS["paper"][0]


@pytest.fixture(scope="module")
def few_poses():
    c = cube_cell.build(3, TrackerConfig(), RIG)
    idx = np.array([0, 27, 52, 79])
    return c.robot, c.q[idx]


def test_reported_covariance_covers_errors_over_rigs(few_poses):
    """Over rigs (a new draw each), the error of a point follows the reported total cov."""
    robot, q = few_poses
    config = CameraRigConfig(
        systematic_errors=CameraErrorModel(), calibration_error=RigCalibrationErrorModel.zero()
    )
    n_rigs = 100
    seeds = np.random.SeedSequence(11).spawn(2 * n_rigs)
    errs = []
    for k in range(n_rigs):
        rig = CameraRig(config, rng=np.random.default_rng(seeds[k]))
        m = rig.measure(robot, q, np.random.default_rng(seeds[n_rigs + k]), repeats=1)["photo_2"]
        assert m.valid.all()
        truth = tf.apply(rig.T_rig_world, robot.target_positions(q)["photo_2"])
        errs.append(m.points - truth)
    errs = np.stack(errs)
    for i in range(len(q)):  # points of one rig are correlated: one point at a time
        d2 = mahalanobis_squared(errs[:, i], m.cov[i])
        lo, hi = stats.chi2.ppf([5e-4, 1 - 5e-4], 3 * n_rigs) / n_rigs
        assert lo < np.mean(d2) < hi, (i, np.mean(d2))
        # the random part alone does not cover them: the systematic part dominates
        assert np.mean(mahalanobis_squared(errs[:, i], m.cov_random[i])) > 30


def test_errors_do_not_average_out(few_poses):
    """More images reduce the random part only: the mean converges to a biased point."""
    robot, q = few_poses
    rig = CameraRig(RIG, rng=np.random.default_rng(4))
    truth = tf.apply(rig.T_rig_world, robot.target_positions(q)["photo_2"])
    exact = rig.measure(robot, q, None, repeats=1, noise=False)["photo_2"]
    many = rig.measure(robot, q, np.random.default_rng(5), repeats=200)["photo_2"]
    bias = exact.points - truth
    assert np.all(np.linalg.norm(bias, axis=1) > 20e-6)
    d2 = mahalanobis_squared(many.points - exact.points, many.cov_random)
    assert np.all(d2 < stats.chi2.ppf(1 - 1e-4, 3)), d2
    np.testing.assert_allclose(many.cov, many.cov_random + many.cov_systematic)


def test_zero_sizes_equal_no_errors(few_poses):
    robot, q = few_poses
    zero = CameraErrorModel(0.0, 6, 0.0, 0.0)
    base = CameraRigConfig.with_layout(LEGACY_LAYOUT)
    a = CameraRig(base, rng=np.random.default_rng(1))
    b = CameraRig(
        base.with_layout(LEGACY_LAYOUT, systematic_errors=zero), rng=np.random.default_rng(1)
    )
    assert a.nonrigid is None and b.nonrigid is not None
    ma = a.measure(robot, q, np.random.default_rng(2))["photo_2"]
    mb = b.measure(robot, q, np.random.default_rng(2))["photo_2"]
    np.testing.assert_allclose(ma.points, mb.points, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ma.cov, mb.cov, rtol=1e-9, atol=1e-20)
    with pytest.raises(ValueError, match="distortion_residual_order"):
        CameraErrorModel(distortion_residual_order=0)
    with pytest.raises(ValueError, match="layout"):
        CameraRigConfig.with_layout("ring")
    # on a config, with_layout keeps its other fields
    kept = CameraRigConfig(centroid_sigma_px=0.1, systematic_errors=zero).with_layout("surround")
    assert kept.centroid_sigma_px == 0.1 and kept.systematic_errors == zero
    assert kept.azimuths_deg == RIG_LAYOUTS["surround"].azimuths_deg
