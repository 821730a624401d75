"""The ISO 9283 pose test on the virtual KR 5 arc."""

import numpy as np
import pytest

from calib.iso9283 import cube_test_points, evaluate
from models.kr5_arc import SMR_OFFSET, nominal_model
from sim.iso9283 import (
    ISO_CUBE_CENTRE_M,
    ISO_CUBE_EDGE_M,
    ISO_FLANGE_ROTATION,
    iso_test_commands,
    run_iso9283_cycles,
)
from sim.robot import Perturbation, PerturbationConfig, RobotErrorConfig, RobotErrorModel, SimRobot

NOMINAL = nominal_model()
DATA_SHEET_RP_M = 0.04e-3  # KUKA KR 5 arc data sheet: pose repeatability (ISO 9283) +-0.04 mm


@pytest.fixture(scope="module")
def commands():
    return iso_test_commands(NOMINAL)


def test_test_poses_put_the_smr_on_the_cube_points_flange_down(commands):
    q, positions = commands
    np.testing.assert_allclose(
        positions, cube_test_points(ISO_CUBE_CENTRE_M, ISO_CUBE_EDGE_M), atol=0
    )
    np.testing.assert_allclose(NOMINAL.point(q, SMR_OFFSET), positions, rtol=0, atol=1e-9)
    np.testing.assert_allclose(
        NOMINAL.forward(q)[:, :3, :3], np.broadcast_to(ISO_FLANGE_ROTATION, (5, 3, 3)), atol=1e-9
    )


def test_robot_without_errors_repeats_exactly_and_ap_is_its_static_error(commands):
    q, positions = commands
    pert = Perturbation.draw(PerturbationConfig(), np.random.default_rng(4))
    robot = SimRobot(pert)
    x = run_iso9283_cycles(robot, q, n_cycles=5)
    res = evaluate(x, positions)
    assert np.all(x == x[0])  # every cycle attains the same positions
    assert np.all(res.rp_m < 1e-15)  # (the barycentre's rounding only)
    static = robot.target_positions(q, frame="base")["smr"] - positions
    np.testing.assert_allclose(res.ap_xyz_m, static, rtol=0, atol=1e-15)
    assert robot.session is None  # the runner ends its session


def test_rp_of_the_default_on_robot_matches_the_data_sheet_over_10_seeds(commands):
    # Every source on at its default size, the arm warm (4 h into the session), 2 s per pose.
    # The robot's RP is the worst of its five poses (what a data sheet states); one seed's
    # 30-cycle RP scatters by about +-10 %. Each of the 10 seeds is held to 25 % of the data
    # sheet, their median to 10 % (tests/scenarios/test_iso9283.py: the same through the
    # tracker, as the scenario measures it).
    q, positions = commands
    rp = []
    for seed in range(10):
        ss = np.random.SeedSequence(seed).spawn(3)
        pert = Perturbation.draw(PerturbationConfig(), np.random.default_rng(ss[0]))
        errors = RobotErrorModel.draw(RobotErrorConfig.all_on(), np.random.default_rng(ss[1]))
        robot = SimRobot(pert, errors=errors)
        x = run_iso9283_cycles(robot, q, np.random.default_rng(ss[2]), t0_s=4 * 3600.0, dwell_s=2.0)
        rp.append(evaluate(x, positions).rp_m.max())
    rp = np.array(rp)
    assert np.median(rp) == pytest.approx(DATA_SHEET_RP_M, rel=0.10), rp
    assert np.all(np.abs(rp / DATA_SHEET_RP_M - 1) < 0.25), rp


def test_each_cycle_is_a_new_visit(commands):
    q, _ = commands
    errors = RobotErrorModel.draw(RobotErrorConfig(repeatability=True), np.random.default_rng(0))
    robot = SimRobot(gravity=False, errors=errors)
    x = run_iso9283_cycles(robot, q, np.random.default_rng(1), n_cycles=3)
    assert x.shape == (3, 5, 3)
    assert np.all(np.linalg.norm(np.diff(x, axis=0), axis=2) > 0)
    again = run_iso9283_cycles(robot, q, np.random.default_rng(1), n_cycles=3)
    assert np.array_equal(x, again)  # same seed, same numbers
