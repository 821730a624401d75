import math

import mujoco
import numpy as np
import pytest

from calib import transforms as tf
from calib.kinematics import JointLimitError
from models.kr5_arc import FIXTURE_TARGETS, HOME_Q, SMR_OFFSET, axes_to_q, nominal_model
from models.kr5_arc.mjcf import TARGET_GEOM_GROUP
from sim.robot import Perturbation, PerturbationConfig, SimRobot

NOMINAL = nominal_model()
LIMITS = NOMINAL.joint_limits
STRETCHED = axes_to_q([0, 0, 0, 0, 0, 0])


def random_q(n, seed=0):
    rng = np.random.default_rng(seed)
    return rng.uniform(LIMITS[:, 0], LIMITS[:, 1], (n, 6))


def base_pose():
    return tf.homogeneous(tf.rotvec_to_matrix([0.1, -0.2, 0.7]), [1.2, -0.4, 0.05])


@pytest.fixture(scope="module")
def rigid_nominal():
    return SimRobot(gravity=False, base_pose=base_pose())


@pytest.fixture(scope="module")
def perturbation():
    return Perturbation.draw(PerturbationConfig(), np.random.default_rng(2016))


@pytest.fixture(scope="module")
def gravity_robot():
    return SimRobot()


# ---------------------------------------------------------------- kinematics
def test_unperturbed_matches_calib_kinematics_1000_configs(rigid_nominal):
    q = random_q(1000)
    t_wb = rigid_nominal.T_world_base
    flange_w = rigid_nominal.flange_pose(q, frame="world")
    np.testing.assert_allclose(flange_w, t_wb @ NOMINAL.forward(q), rtol=0, atol=1e-9)
    flange_b = rigid_nominal.flange_pose(q, frame="base")
    np.testing.assert_allclose(flange_b, NOMINAL.forward(q), rtol=0, atol=1e-9)
    world = rigid_nominal.target_positions(q, frame="world")
    base = rigid_nominal.target_positions(q, frame="base")
    normals = rigid_nominal.target_normals(q, frame="base")
    assert set(world) == {"smr", "photo_0", "photo_1", "photo_2", "photo_3"}
    for t in FIXTURE_TARGETS:
        expected = NOMINAL.point(q, t.offset)
        np.testing.assert_allclose(base[t.name], expected, rtol=0, atol=1e-9)
        np.testing.assert_allclose(world[t.name], tf.apply(t_wb, expected), rtol=0, atol=1e-9)
        rot = NOMINAL.forward(q)[:, :3, :3]
        np.testing.assert_allclose(normals[t.name], rot @ t.normal, rtol=0, atol=1e-12)


def test_positions_and_normals_in_one_pass_match_calib_kinematics(rigid_nominal):
    q = random_q(50, seed=3)
    t_wb = rigid_nominal.T_world_base
    fwd = NOMINAL.forward(q)
    for frame, t in (("base", np.eye(4)), ("world", t_wb)):
        pos, nrm = rigid_nominal.target_positions_and_normals(q, frame=frame)
        assert set(pos) == set(nrm) == {"smr", "photo_0", "photo_1", "photo_2", "photo_3"}
        for tgt in FIXTURE_TARGETS:
            expected = tf.apply(t, NOMINAL.point(q, tgt.offset))
            np.testing.assert_allclose(pos[tgt.name], expected, rtol=0, atol=1e-9)
            expected_n = (t[:3, :3] @ fwd[:, :3, :3]) @ tgt.normal
            np.testing.assert_allclose(nrm[tgt.name], expected_n, rtol=0, atol=1e-12)
    one_pos, one_nrm = rigid_nominal.target_positions_and_normals(q[0])
    assert one_pos["smr"].shape == one_nrm["smr"].shape == (3,)
    with pytest.raises(ValueError, match="frame"):
        rigid_nominal.target_positions_and_normals(q, frame="tool")


def test_single_configuration_shapes(rigid_nominal):
    p = rigid_nominal.target_positions(HOME_Q, frame="base")
    assert p["smr"].shape == (3,)
    assert rigid_nominal.flange_pose(HOME_Q).shape == (4, 4)
    np.testing.assert_allclose(p["smr"], NOMINAL.point(HOME_Q, SMR_OFFSET), atol=1e-12)


def _true_points(pert, q, offset):
    """Independent numpy composition of A_nom(q + off) @ E_i, fixture shifted in the flange."""
    links = NOMINAL.link_transforms(q + pert.joint_offsets) @ pert.error_transforms()
    t = np.broadcast_to(np.eye(4), (q.shape[0], 4, 4))
    for i in range(6):
        t = t @ links[:, i]
    p = np.broadcast_to(np.asarray(offset) + pert.fixture_offset, (q.shape[0], 3))
    return tf.apply(t, p), t


def test_perturbed_robot_is_the_documented_composition(perturbation):
    robot = SimRobot(perturbation, gravity=False, base_pose=base_pose())
    q = random_q(1000, seed=1)
    pos = robot.target_positions(q, frame="base")
    for t in FIXTURE_TARGETS:
        expected, _ = _true_points(perturbation, q, t.offset)
        np.testing.assert_allclose(pos[t.name], expected, rtol=0, atol=1e-9)
    _, flange = _true_points(perturbation, q, np.zeros(3))
    np.testing.assert_allclose(robot.flange_pose(q, frame="base"), flange, rtol=0, atol=1e-9)


def test_perturbed_differs_by_tenths_to_a_few_mm(perturbation):
    robot = SimRobot(perturbation, gravity=False)
    q = random_q(1000, seed=2)
    err = np.linalg.norm(robot.target_positions(q)["smr"] - NOMINAL.point(q, SMR_OFFSET), axis=1)
    err_mm = err * 1e3
    assert 0.1 < np.median(err_mm) < 3.0, np.median(err_mm)
    assert err_mm.max() < 6.0
    assert np.percentile(err_mm, 5) > 0.02


def test_perturbed_errors_scale_with_magnitudes():
    q = random_q(300, seed=3)
    med = []
    for scale in (1.0, 2.0):
        c = PerturbationConfig(
            link_translation_std_m=0.2e-3 * scale,
            link_rotation_std_rad=math.radians(0.02) * scale,
            joint_offset_std_rad=math.radians(0.02) * scale,
            fixture_std_m=0.2e-3 * scale,
        )
        robot = SimRobot(Perturbation.draw(c, np.random.default_rng(9)), gravity=False)
        d = robot.target_positions(q)["smr"] - NOMINAL.point(q, SMR_OFFSET)
        med.append(np.median(np.linalg.norm(d, axis=1)))
    assert med[1] / med[0] == pytest.approx(2.0, rel=1e-3)


def test_dh_expressible_robot_equals_its_true_dh_model():
    pert = Perturbation.draw(
        PerturbationConfig(dh_expressible_only=True), np.random.default_rng(77)
    )
    robot = SimRobot(pert, gravity=False)
    true = pert.true_dh_model(NOMINAL)
    q = random_q(500, seed=4)
    pos = robot.target_positions(q, frame="base")
    for t in FIXTURE_TARGETS:
        expected = true.point(q, pert.true_target_offset(t.offset))
        np.testing.assert_allclose(pos[t.name], expected, rtol=0, atol=1e-9)


def test_full_6dof_error_moves_points_off_any_dh_row():
    # A tilt of axis 3 towards axis 2 (rotation about link 2's common normal direction y):
    # D-H cannot express it, the simulator must still apply it.
    errors = np.zeros((6, 6))
    errors[1, 1] = math.radians(0.02)
    robot = SimRobot(Perturbation(link_errors=errors), gravity=False)
    q = random_q(50, seed=5)
    expected, _ = _true_points(robot.perturbation, q, SMR_OFFSET)
    got = robot.target_positions(q, frame="base")["smr"]
    np.testing.assert_allclose(got, expected, atol=1e-9)
    assert np.max(np.linalg.norm(got - NOMINAL.point(q, SMR_OFFSET), axis=1)) > 1e-4


# ---------------------------------------------------------------- gravity
def test_gravity_off_is_identity():
    robot = SimRobot(gravity=False)
    q = random_q(20, seed=6)
    assert np.array_equal(robot.deflected(q), q)
    assert not np.any(robot.model.opt.gravity)
    np.testing.assert_allclose(robot.settle(q[0]), q[0], atol=1e-12)


def test_gravity_sag_sign_and_size(gravity_robot):
    q = STRETCHED
    q_true = gravity_robot.deflected(q)
    dz = gravity_robot.flange_pose(q, frame="world")[2, 3] - NOMINAL.forward(q)[2, 3]
    sag = np.linalg.norm(gravity_robot.flange_pose(q)[:3, 3] - NOMINAL.forward(q)[:3, 3])
    # stretched horizontally: the flange drops, by a few tenths of a mm
    assert dz < 0
    assert 0.1e-3 < sag < 1.0e-3, sag
    # joint 1 (vertical axis) feels no gravity; joint 2 sags most
    assert q_true[0] == q[0]
    assert np.argmax(np.abs(q_true - q)) == 1
    # upper arm up (home): much less sag at the shoulder than stretched
    home_dq = gravity_robot.deflected(HOME_Q) - HOME_Q
    assert abs(home_dq[1]) < 0.5 * abs(q_true[1] - q[1])
    # sag is the gravity torque over the stiffness
    g = gravity_robot.gravity_torque(q_true)
    np.testing.assert_allclose(q_true, q - g / gravity_robot.stiffness, atol=1e-15)


def test_sag_scales_inversely_with_stiffness(gravity_robot):
    stiff = SimRobot(stiffness=2 * gravity_robot.stiffness)
    d1 = gravity_robot.deflected(STRETCHED) - STRETCHED
    d2 = stiff.deflected(STRETCHED) - STRETCHED
    np.testing.assert_allclose(d2, d1 / 2, rtol=2e-3, atol=1e-12)


def test_ceiling_mounted_robot_still_sags_down():
    flip = tf.homogeneous(tf.rot_x(np.pi), [0.0, 0.0, 2.5])
    robot = SimRobot(base_pose=flip)
    nominal_world = flip @ NOMINAL.forward(STRETCHED)
    dz = robot.flange_pose(STRETCHED)[2, 3] - nominal_world[2, 3]
    assert dz < -0.1e-3


def test_fixed_point_equals_stepped_rest_state(gravity_robot):
    at_upper = np.array([0.0, LIMITS[1, 1], LIMITS[2, 1], 0.0, LIMITS[4, 1], 0.0])
    at_lower = np.array([0.0, LIMITS[1, 0] + 1.2, LIMITS[2, 0], 0.0, LIMITS[4, 0], 0.0])
    qs = np.vstack([STRETCHED, HOME_Q, at_upper, at_lower, random_q(4, seed=8)])
    for q in qs:
        rest = gravity_robot.settle(q)
        np.testing.assert_allclose(gravity_robot.deflected(q), rest, rtol=0, atol=1e-9)
        assert np.max(np.abs(rest - q)) > 1e-6  # there was something to settle


def test_perturbed_gravity_robot_equals_stepped_rest(perturbation):
    robot = SimRobot(perturbation, base_pose=base_pose())
    q = random_q(1, seed=9)[0]
    np.testing.assert_allclose(robot.deflected(q), robot.settle(q), rtol=0, atol=1e-9)


def test_gravity_torque_equals_qfrc_bias_at_rest(gravity_robot):
    q = random_q(3, seed=10)
    g = gravity_robot.gravity_torque(q)
    d = mujoco.MjData(gravity_robot.model)
    for k in range(3):
        d.qpos[:] = q[k]
        mujoco.mj_forward(gravity_robot.model, d)
        np.testing.assert_allclose(g[k], d.qfrc_bias, atol=1e-10)


# ---------------------------------------------------------------- MuJoCo state
def test_set_configuration_updates_scene_and_cameras():
    def add_flange_camera(spec):
        spec.body("flange").add_camera(name="flange_cam", pos=[0.0, 0.0, 0.05])

    def add_block(spec):
        body = spec.worldbody.add_body(name="tracker_stand", pos=[2.5, 0.0, 0.0])
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.1, 0.1, 0.5])

    robot = SimRobot(scene_decorators=(add_flange_camera, add_block))
    assert robot.model.body("tracker_stand").id > 0
    np.testing.assert_array_equal(robot.data.ctrl, HOME_Q)  # built at home, scene current
    np.testing.assert_array_equal(robot.data.qpos, robot.deflected(HOME_Q))
    q = axes_to_q([20, -70, 110, 10, 40, 30])
    q_true = robot.set_configuration(q)
    np.testing.assert_array_equal(q_true, robot.deflected(q))
    np.testing.assert_array_equal(robot.data.qpos, q_true)
    np.testing.assert_array_equal(robot.data.ctrl, q)
    cam = robot.model.camera("flange_cam").id
    flange = robot.flange_pose(q)
    np.testing.assert_allclose(robot.data.cam_xpos[cam], tf.apply(flange, [0, 0, 0.05]), atol=1e-12)
    smr_site = robot.target_site_id("smr")
    np.testing.assert_allclose(
        robot.data.site_xpos[smr_site], robot.target_positions(q)["smr"], atol=1e-15
    )
    geom = robot.target_geom_id("smr")
    np.testing.assert_allclose(robot.data.geom_xpos[geom], robot.data.site_xpos[smr_site])


def test_ids_and_groups(gravity_robot):
    m = gravity_robot.model
    for name in gravity_robot.target_names:
        gid = gravity_robot.target_geom_id(name)
        assert m.geom(gid).name == name
        assert m.geom_group[gid] == TARGET_GEOM_GROUP
        assert m.geom_bodyid[gid] in gravity_robot.robot_body_ids
    names = {m.body(b).name for b in gravity_robot.robot_body_ids}
    assert {"base", "link1", "link6", "flange", "fixture"} <= names
    arm = [g for g in range(m.ngeom) if m.geom_bodyid[g] in gravity_robot.robot_body_ids]
    groups = {int(m.geom_group[g]) for g in arm}
    assert groups == {gravity_robot.robot_geom_group, TARGET_GEOM_GROUP}
    assert not np.any(m.geom_contype[arm]) and not np.any(m.geom_conaffinity[arm])


# ---------------------------------------------------------------- bad input
def test_bad_input_names_the_argument(gravity_robot):
    with pytest.raises(ValueError, match="q must have shape"):
        gravity_robot.target_positions(np.zeros((3, 5)))
    with pytest.raises(ValueError, match="NaN"):
        gravity_robot.deflected([0, 0, np.nan, 0, 0, 0])
    with pytest.raises(JointLimitError, match="joint 3"):
        gravity_robot.flange_pose(axes_to_q([0, -90, 170, 0, 0, 0]))
    with pytest.raises(ValueError, match="q_cmd"):
        gravity_robot.set_configuration(np.zeros((2, 6)))
    with pytest.raises(ValueError, match="frame"):
        gravity_robot.target_positions(HOME_Q, frame="tracker")
    with pytest.raises(ValueError, match="name"):
        gravity_robot.target_geom_id("photo_9")
    with pytest.raises(ValueError, match="stiffness"):
        SimRobot(stiffness=[1e5, 1e5, -1.0, 1e4, 1e4, 1e4])
    with pytest.raises(ValueError, match="stiffness"):
        SimRobot(stiffness=[1e5] * 5)
    with pytest.raises(ValueError, match="base_pose"):
        SimRobot(base_pose=np.diag([1.0, 1.0, -1.0, 1.0]))
    with pytest.raises(ValueError, match="base_pose"):
        SimRobot(base_pose=np.eye(3))
    with pytest.raises(ValueError, match="perturbation"):
        SimRobot(perturbation=PerturbationConfig())
    with pytest.raises(ValueError, match="gravity"):
        SimRobot(gravity="off")
    with pytest.raises(ValueError, match="tol"):
        gravity_robot.deflected(HOME_Q, tol=-1.0)
    with pytest.raises(ValueError, match="max_iter"):
        gravity_robot.deflected(HOME_Q, max_iter=1, tol=1e-300)
    assert "gravity=True" in repr(gravity_robot)
    with pytest.raises(ValueError, match="scene_decorators"):
        SimRobot(scene_decorators=("not callable",))


def test_hard_stops_lie_beyond_the_software_limits(gravity_robot):
    rng = gravity_robot.model.jnt_range
    margin = np.radians(2.0)
    np.testing.assert_allclose(rng, LIMITS + [-margin, margin], atol=1e-15)
    np.testing.assert_allclose(gravity_robot.model.actuator_ctrlrange, LIMITS, atol=0)


# ---------------------------------------------------------------- python -m sim
def test_main_report_prints_tables_in_mm_and_deg(capsys):
    from sim.__main__ import NAMED_POSES_DEG, main

    assert main(["--seed", "3"]) == 0
    text = capsys.readouterr().out
    assert "d [mm]" in text and "alpha [deg]" in text and "seed 3" in text
    assert "joint offsets [deg]" in text and "fixture offset [mm]" in text
    rows = {line.split("  ")[0].strip(): line for line in text.splitlines()}
    pert = Perturbation.draw(PerturbationConfig(), np.random.default_rng(3))
    robot = SimRobot(pert)
    for name, axes in NAMED_POSES_DEG.items():
        q = axes_to_q(axes)
        err = np.linalg.norm(robot.flange_pose(q)[:3, 3] - NOMINAL.forward(q)[:3, 3]) * 1e3
        smr = np.linalg.norm(robot.target_positions(q)["smr"] - NOMINAL.point(q, SMR_OFFSET))
        fields = rows[name].split()
        assert float(fields[-4]) == pytest.approx(err, abs=6e-4)
        assert float(fields[-3]) == pytest.approx(smr * 1e3, abs=6e-4)
    main(["--seed", "4", "--no-gravity"])
    other = capsys.readouterr().out
    assert "gravity off" in other and other != text


def test_set_configuration_with_known_rest_angles_equals_solving_them(gravity_robot):
    """Sensors pass the batch's fixed point row by row: the MuJoCo state must be the same."""
    q = np.array(
        [
            axes_to_q([10.0, -70.0, 80.0, 20.0, 40.0, 15.0]),
            axes_to_q([-25.0, -100.0, 110.0, -30.0, 60.0, 0.0]),
        ]
    )
    q_true = gravity_robot.deflected(q)
    for i in range(2):
        solved = gravity_robot.set_configuration(q[i])
        xpos = gravity_robot.data.geom_xpos.copy()
        given = gravity_robot.set_configuration(q[i], q_true=q_true[i])
        np.testing.assert_allclose(given, solved, rtol=0, atol=1e-14)
        np.testing.assert_allclose(gravity_robot.data.geom_xpos, xpos, rtol=0, atol=1e-14)
    with pytest.raises(ValueError, match=r"q_true must be finite joint angles of shape \(6,\)"):
        gravity_robot.set_configuration(q[0], q_true=q_true)
    with pytest.raises(ValueError, match="q_true must be finite"):
        gravity_robot.set_configuration(q[0], q_true=np.full(6, np.nan))


def test_python_m_sim_fits_in_100_columns():
    from sim.__main__ import report

    lines = report(0).splitlines()
    assert max(len(line) for line in lines) <= 100, max(lines, key=len)
