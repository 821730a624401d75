"""Tests of scenarios.pipeline.poses: regions, calibration poses, planner and test poses."""

from __future__ import annotations

import numpy as np
import pytest

from calib.identifiability import analyse
from models.kr5_arc import SMR_OFFSET, nominal_model
from scenarios.pipeline import poses, regions

FACING = np.array([2.5, 0.0, 0.9])


@pytest.fixture(scope="module")
def calib_set():
    model = nominal_model()
    return poses.calibration_poses(
        model,
        np.random.default_rng(11),
        facing_point=FACING,
        n_candidates=150,
        planner_model=nominal_model(hayati=True),
        n_random=20,
    )


def test_regions_match_paper():
    assert list(regions.REGIONS) == ["O", "O1", "O2", "O3", "O4", "O5"]
    np.testing.assert_allclose(regions.REGIONS["O"].centre_m, [0.75, 0.0, 1.0])
    np.testing.assert_allclose(regions.REGIONS["O5"].centre_m, [0.94, -0.96, 0.45])
    assert all(r.radius_m == 0.2 for r in regions.REGIONS.values())


def test_sample_ball_uniform_and_deterministic():
    rng = np.random.default_rng(0)
    p = regions.sample_ball([1.0, 2.0, 3.0], 0.2, 20000, rng)
    r = np.linalg.norm(p - [1.0, 2.0, 3.0], axis=1)
    assert r.max() <= 0.2
    # Uniform in the ball: P(r < R/2) = 1/8; mean of r = 3R/4.
    assert np.mean(r < 0.1) == pytest.approx(0.125, abs=0.01)
    assert np.mean(r) == pytest.approx(0.15, abs=0.002)
    np.testing.assert_array_equal(
        regions.sample_ball([0, 0, 0], 0.2, 5, np.random.default_rng(3)),
        regions.sample_ball([0, 0, 0], 0.2, 5, np.random.default_rng(3)),
    )
    with pytest.raises(ValueError, match="Generator"):
        regions.sample_ball([0, 0, 0], 0.2, 5, 3)  # type: ignore[arg-type]


def test_draw_targets_face_the_sensor():
    rng = np.random.default_rng(1)
    pos, rot = regions.draw_targets(
        regions.REGIONS["O"], 500, rng, facing_point=FACING, tilt_max_deg=20
    )
    los = FACING - pos
    los /= np.linalg.norm(los, axis=1, keepdims=True)
    tilt = np.degrees(np.arccos(np.clip(np.einsum("ni,ni->n", rot[:, :, 2], los), -1, 1)))
    assert tilt.max() <= 20.0 + 1e-9
    assert tilt.max() > 15.0  # varied, not fixed
    np.testing.assert_allclose(
        np.einsum("nji,njk->nik", rot, rot), np.broadcast_to(np.eye(3), rot.shape), atol=1e-12
    )
    assert np.all(np.linalg.det(rot) > 0)
    with pytest.raises(ValueError, match="tilt_max_deg"):
        regions.draw_targets(regions.REGIONS["O"], 3, rng, facing_point=FACING, tilt_max_deg=95)


def test_calibration_poses_feasible(calib_set):
    chosen, plan, _ = calib_set
    model = nominal_model()
    assert len(chosen) == 60
    assert regions.REGIONS["O"].contains(chosen.positions).all()
    # Reachable: nominal IK puts the SMR on the target; inside joint limits.
    np.testing.assert_allclose(model.point(chosen.q, SMR_OFFSET), chosen.positions, atol=1e-8)
    lo, hi = model.joint_limits.T
    assert np.all((chosen.q >= lo) & (chosen.q <= hi))
    flange = model.forward(chosen.q)
    np.testing.assert_allclose(flange[:, :3, :3], chosen.rotations, atol=1e-8)
    # Wrist really varies (joint 4, 5, 6 spans), so wrist parameters are excited.
    assert np.all(np.ptp(chosen.q[:, 3:], axis=0) > np.radians(20))
    # The planner's set is full rank on the default parameters and better than random.
    rep = analyse(nominal_model(hayati=True), chosen.q, SMR_OFFSET, "candidates")
    assert rep.rank == len(plan.parameters)
    assert plan.o1 == pytest.approx(rep.observability.O1, rel=1e-9)
    rep_kept = analyse(nominal_model(hayati=True), chosen.q, SMR_OFFSET, plan.parameters)
    assert plan.condition_number == pytest.approx(rep_kept.condition_number, rel=1e-9)
    assert plan.o1_gain > 1.05
    assert plan.condition_gain > 1.1
    assert "D-optimal" in plan.summary()


def test_deterministic():
    model = nominal_model()
    a = poses.region_test_poses(model, "O2", np.random.default_rng(5), facing_point=FACING, n=10)
    b = poses.region_test_poses(model, "O2", np.random.default_rng(5), facing_point=FACING, n=10)
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.positions, b.positions)


def test_region_poses_exclude_calibration_points(calib_set):
    chosen, _, _ = calib_set
    model = nominal_model()
    test = poses.region_test_poses(
        model,
        "O",
        np.random.default_rng(2),
        facing_point=FACING,
        n=30,
        exclude=chosen.positions,
        min_separation_m=0.02,
    )
    assert len(test) == 30
    d = np.linalg.norm(test.positions[:, None] - chosen.positions[None], axis=2).min(axis=1)
    assert d.min() >= 0.02
    assert test.rejected["too close to a calibration point"] > 0


def test_visibility_rejections_counted():
    model = nominal_model()

    def visible(q):
        ok = q[:, 0] > 0.0  # a fake tracker seeing only the +y half
        return ok, np.where(ok, "", "beam blocked by link4 (test)")

    ps = poses.region_test_poses(
        model, "O", np.random.default_rng(4), facing_point=FACING, n=20, visible=visible
    )
    assert np.all(ps.q[:, 0] > 0.0)
    assert ps.rejected["beam blocked by link4"] > 0


def test_unreachable_region_fails_clearly():
    model = nominal_model()
    far = regions.Region("far", np.array([3.0, 0.0, 1.0]))
    with pytest.raises(ValueError, match="region far: only 0 of 5 feasible poses"):
        poses.region_test_poses(
            model, far, np.random.default_rng(0), facing_point=[5.0, 0, 1.0], n=5, max_draws=40
        )
