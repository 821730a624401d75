"""The robot base's mounting tilt: drawn per seed, seen by the levelled sensors, absorbed."""

from __future__ import annotations

import numpy as np
import pytest

from calib import transforms as tf
from calib.registration import register
from scenarios.pipeline.axis_method import axis_rotation
from scenarios.pipeline.cube_plan import plan_paper_cube
from sim.cell import CellConfig, build_cell
from sim.robot import DEFAULT_BASE_TILT_STD_RAD, draw_base_tilt, tilted_base_pose

TILT_ONLY = CellConfig.ideal().with_(base_tilt=True)
#: Every fourth pose of the paper's cube, planned in the level cell (the program is written once).
Q_CUBE = plan_paper_cube(build_cell(CellConfig.ideal(), 0)).q_cmd[::4].copy()


def _registered_rotation(cell):
    m = cell.measure_tracker(Q_CUBE, repeats=1)
    pts, _, idx = m.valid_points()
    assert idx.size >= 6
    nominal = cell.robot.nominal_target_positions(Q_CUBE)["smr"][idx]
    return register(nominal, pts, "svd").rotation


def test_tilt_is_drawn_per_seed_at_its_stated_size():
    w = np.array([draw_base_tilt(np.random.default_rng(s)) for s in range(400)])
    assert np.all(w[:, 2] == 0)
    # per-axis std inside a generous band of the chi-square spread for 400 draws
    std = w[:, :2].std(axis=0)
    assert np.all(np.abs(std / DEFAULT_BASE_TILT_STD_RAD - 1) < 0.12), std
    a, b = build_cell(TILT_ONLY, 3), build_cell(TILT_ONLY, 4)
    assert not np.array_equal(a.base_tilt_rad, b.base_tilt_rad)
    assert np.array_equal(build_cell(TILT_ONLY, 3).base_tilt_rad, a.base_tilt_rad)


def test_registered_rotation_tilts_by_the_drawn_angle():
    on, off = build_cell(TILT_ONLY, 1), build_cell(CellConfig.ideal(), 1)
    w = on.base_tilt_rad
    d = _registered_rotation(on) @ _registered_rotation(off).T
    # T_tracker_base = T_tracker_world T_world_base: the tilt, seen in the tracker's axes
    r_tw = on.tracker.T_tracker_world[:3, :3]
    expected = r_tw @ tf.rotvec_to_matrix(w) @ r_tw.T
    assert tf.rotation_angle(d @ expected.T) < 1e-9
    assert tf.rotation_angle(d) == pytest.approx(np.linalg.norm(w), rel=1e-6)
    np.testing.assert_allclose(on.T_world_base, tilted_base_pose(np.eye(4), w), atol=0)


def test_gravity_in_the_base_frame_is_tilted_and_the_sag_follows():
    cfg = TILT_ONLY.with_(gravity=True)
    on, off = build_cell(cfg, 2), build_cell(cfg.with_(base_tilt=False), 2)
    r_tilt = on.T_world_base[:3, :3]
    g_on = on.robot.gravity_torque(Q_CUBE)
    # The same as a level robot whose gravity vector is the tilted one, in its base frame.
    off.robot.model.opt.gravity[:] = r_tilt.T @ np.array([0.0, 0.0, -9.81])
    try:
        np.testing.assert_allclose(g_on, off.robot.gravity_torque(Q_CUBE), rtol=1e-9, atol=1e-9)
    finally:
        off.robot.model.opt.gravity[:] = [0.0, 0.0, -9.81]
    g_off = off.robot.gravity_torque(Q_CUBE)
    assert np.all(g_off[:, 0] == pytest.approx(0.0, abs=1e-9))  # a level base never loads axis 1
    # Tilted, axis 1 carries the horizontal component |w| g of the moving masses' weight on
    # their lever about it (below the reach, 1.5 m).
    tilt = np.linalg.norm(on.base_tilt_rad)
    model = on.robot.model
    moving = sum(model.body_mass[model.body(f"link{i}").id] for i in range(1, 7))
    assert 1e-3 < np.max(np.abs(g_on[:, 0])) < tilt * 9.81 * moving * 1.5
    sag_on = on.robot.deflected(Q_CUBE) - Q_CUBE
    np.testing.assert_allclose(sag_on[:, 0], -g_on[:, 0] / on.robot.stiffness[0], rtol=1e-3)


def test_switched_off_the_cell_is_level_and_unchanged():
    for cfg in (CellConfig.legacy(), CellConfig.ideal(), CellConfig().with_(base_tilt=False)):
        cell = build_cell(cfg, 0)
        assert np.array_equal(cell.T_world_base, np.eye(4))
        assert np.array_equal(cell.base_tilt_rad, np.zeros(3))
    assert CellConfig().base_tilt and not CellConfig.legacy().base_tilt
    a = build_cell(CellConfig.legacy(), 0)
    b = build_cell(CellConfig.legacy().with_(base_tilt=True), 0)
    np.testing.assert_array_equal(a.perturbation.link_errors, b.perturbation.link_errors)
    np.testing.assert_array_equal(
        a.measure_tracker(Q_CUBE[:2]).points,
        build_cell(CellConfig.legacy(), 0).measure_tracker(Q_CUBE[:2]).points,
    )


@pytest.mark.parametrize("origin", ["perpendicular", "readings"])
def test_method_19_absorbs_the_tilt(origin):
    cell = build_cell(TILT_ONLY, 5)
    assert np.linalg.norm(cell.base_tilt_rad) > 1e-4
    reg, _ = axis_rotation(
        cell,
        Q_CUBE[len(Q_CUBE) // 2],
        axes=(1, 2),
        span_deg=20.0,
        points=7,
        repeats=1,
        origin=origin,
    )
    d = reg.T_sensor_base @ tf.inverse(cell.T_sensor_base(cell.tracker))
    # noise-free, nominal robot: exact up to the solver, although the base is tilted
    assert tf.rotation_angle(d[:3, :3]) < 1e-8 * np.linalg.norm(cell.base_tilt_rad) + 1e-10
    assert np.linalg.norm(d[:3, 3]) < 1e-9


def test_cli_flags_switch_the_tilt():
    from scenarios.cli import cell_config_from_args, scenario_parser

    p = scenario_parser("x", "x", default_out="out")
    assert cell_config_from_args(p.parse_args([])).base_tilt
    assert not cell_config_from_args(p.parse_args(["--no-base-tilt"])).base_tilt
    assert cell_config_from_args(p.parse_args(["--no-base-tilt"])).ml_covariances
    floor = cell_config_from_args(p.parse_args(["--no-error-floor"]))
    # the error sources of legacy(); the rig stays where --rig-layout puts it
    assert floor.rig_layout == "paper"
    assert floor == CellConfig.legacy().with_(rig_layout="paper")
    old_rig = cell_config_from_args(
        p.parse_args(["--no-error-floor", "--rig-layout", "paper_2016_v1"])
    )
    assert old_rig == CellConfig.legacy()
    assert cell_config_from_args(p.parse_args(["--ideal"])) == CellConfig.ideal()


def test_programs_are_planned_without_the_unknown_tilt():
    """The user plans with the base as installed: the cube's commands are the same whatever the
    cell's (unknown) tilt, and so the robot prior that ml needs is computed once per program."""
    from sim.cell import nominal_point_errors

    cells = [build_cell(CellConfig(), seed) for seed in (0, 1)]
    assert not np.allclose(cells[0].T_world_base, cells[1].T_world_base)  # different tilts
    for cell in cells:
        np.testing.assert_array_equal(cell.T_world_base_planned, np.eye(4))
    q0, q1 = (plan_paper_cube(cell).q_cmd for cell in cells)
    np.testing.assert_array_equal(q0, q1)
    first = nominal_point_errors(cells[0].config, q0, draws=2)
    assert nominal_point_errors(cells[1].config, q1, draws=2) is first  # cached
