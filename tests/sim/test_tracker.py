import numpy as np
import pytest

from calib import transforms as tf
from calib.ik import solve
from calib.uncertainty import chi2_consistency, covariance_along_across
from models.kr5_arc import SMR_OFFSET
from sim.robot import Perturbation, PerturbationConfig, SimRobot
from sim.tracker import LaserTracker, TrackerConfig, default_tracker_pose, second_station_pose
from tests.sim.readings import assert_readings_follow

# a pose found by seeded search (sim report): the SMR faces the default station but the upper
# arm (link2) lies across the beam
Q_BLOCKED = np.array([-2.60638368, -1.00511243, 0.77058773, 3.0171181, -1.87211023, 3.43056039])
CUBE = np.array([[0.9, 0.0, 0.8], [1.1, 0.2, 1.0], [1.0, 0.1, 0.9], [0.75, 0.0, 1.0]])


def _facing(p, target):
    z = target - p
    z /= np.linalg.norm(z)
    x = np.cross([0, 0, 1.0], z)
    x /= np.linalg.norm(x)
    return np.stack([x, np.cross(z, x), z], 1)


@pytest.fixture(scope="module")
def cell():
    trk = LaserTracker()
    trk2 = LaserTracker(T_world_tracker=second_station_pose(), name="tracker_b")
    far = LaserTracker(T_world_tracker=tf.homogeneous(tf.rot_z(3.0), [6.5, 0.4, 1.3]), name="far")
    pert = Perturbation.draw(PerturbationConfig(), np.random.default_rng(7))
    robot = SimRobot(pert, scene_decorators=[trk.add_to_spec, trk2.add_to_spec, far.add_to_spec])
    return robot, trk, trk2, far


def _poses(robot, trk, pts=CUBE):
    r = np.stack([_facing(p, trk.head_position) for p in pts])
    return solve(robot.nominal, pts, SMR_OFFSET, orientations=r).q


def test_station_is_far_and_rotated():
    t = default_tracker_pose()
    assert 2.0 < np.linalg.norm(t[:3, 3] - [1.0, 0.1, 0.9]) < 3.0
    assert np.degrees(tf.rotation_angle(t[:3, :3])) > 90
    t2 = second_station_pose()
    assert np.linalg.norm(t2[:3, 3] - t[:3, 3]) > 1.5


def test_noise_free_returns_truth_in_tracker_frame(cell):
    robot, trk, trk2, _ = cell
    for sensor in (trk, trk2):
        q = _poses(robot, sensor)
        m = sensor.measure(robot, q, None, noise=False)
        assert m.valid.all(), m.reasons
        truth = tf.apply(tf.inverse(sensor.T_world_tracker), robot.target_positions(q)["smr"])
        assert np.abs(m.points - truth).max() < 1e-9
        assert m.frame == "tracker" and m.n_repeats == 20


def test_same_seed_same_numbers(cell):
    robot, trk, *_ = cell
    q = _poses(robot, trk)
    a = trk.measure(robot, q, np.random.default_rng(3))
    b = trk.measure(robot, q, np.random.default_rng(3))
    assert np.array_equal(a.points, b.points)


@pytest.mark.parametrize("station", [0, 1, 2])
def test_statistics_single_readings_and_anisotropy(cell, station):
    robot, *trks = cell
    trk = trks[station]
    q = _poses(robot, trk, CUBE[:2])
    m = trk.measure(robot, q, np.random.default_rng(10 + station), repeats=2500, return_raw=True)
    truth = tf.apply(trk.T_tracker_world, robot.target_positions(q)["smr"])
    for i in range(2):
        e = m.raw[i] - truth[i]
        single = m.cov[i] * m.n_repeats
        assert_readings_follow(e, single)
        r = np.linalg.norm(truth[i])
        u = truth[i] / r
        along = e @ u
        across = np.linalg.norm(e - along[:, None] * u, axis=1) / np.sqrt(2)
        assert np.std(along) == pytest.approx(trk.config.sigma_range(r), rel=0.05)
        assert np.sqrt(np.mean(across**2)) == pytest.approx(
            trk.config.sigma_transverse(r), rel=0.05
        )
        s_al, s_ac = covariance_along_across(single, truth[i])
        assert s_ac / s_al > 2.0  # several times wider across the beam than along it


def test_statistics_of_means_chi_square(cell):
    robot, trk, *_ = cell
    q = _poses(robot, trk)
    qq = np.repeat(q, 500, axis=0)  # 2000 means of 20 readings
    m = trk.measure(robot, qq, np.random.default_rng(11))
    truth = tf.apply(trk.T_tracker_world, robot.target_positions(qq)["smr"])
    e = m.points - truth
    _, p, ok = chi2_consistency(e, m.cov)
    assert ok, p
    assert np.sum(e**2) == pytest.approx(np.trace(m.cov, axis1=1, axis2=2).sum(), rel=0.05)


def test_smr_facing_away_is_missing_with_reason(cell):
    robot, trk, *_ = cell
    q = _poses(robot, trk, CUBE[:1])
    # turn joint 6's partner so the SMR points 90 degrees away: tilt the wrist
    q_away = q.copy()
    q_away[0, 4] += np.radians(60)
    m = trk.measure(robot, np.vstack([q, q_away]), np.random.default_rng(0))
    assert m.valid.tolist() == [True, False]
    assert "smr faces away" in m.reasons[1] and "> 30 deg" in m.reasons[1]
    assert np.all(np.isnan(m.points[1])) and np.all(np.isnan(m.cov[1]))
    assert m.valid_points()[2].tolist() == [0]
    with pytest.raises(ValueError, match="not measured"):
        m.require_all_valid()


def test_arm_blocks_beam(cell):
    robot, trk, *_ = cell
    m = trk.measure(robot, Q_BLOCKED, np.random.default_rng(0))
    assert not m.valid[0]
    assert m.reasons[0].startswith("beam blocked by link"), m.reasons[0]
    # the same SMR position seen from the second station is not blocked by that link
    # (the miss comes from the scene, not from the pose alone)
    n = robot.target_normals(Q_BLOCKED)["smr"]
    to_head = trk.head_position - robot.target_positions(Q_BLOCKED)["smr"]
    assert np.degrees(np.arccos(n @ to_head / np.linalg.norm(to_head))) < 30.0


def test_visibility_is_measure_s_test_without_readings(cell):
    robot, trk, *_ = cell
    q = _poses(robot, trk, CUBE[:2])
    q_away = q[:1].copy()
    q_away[0, 4] += np.radians(60)
    q_all = np.vstack([q, q_away, Q_BLOCKED[None]])
    valid, reasons, pts = trk.visibility(robot, q_all)
    assert valid.tolist() == [True, True, False, False]
    assert reasons[0] == reasons[1] == ""
    assert "smr faces away" in reasons[2]
    assert reasons[3].startswith("beam blocked by link"), reasons[3]
    np.testing.assert_array_equal(pts, robot.target_positions(q_all)["smr"])
    m = trk.measure(robot, q_all, np.random.default_rng(0))
    assert m.valid.tolist() == valid.tolist() and m.reasons.tolist() == reasons.tolist()
    one_valid, one_reason, _ = trk.visibility(robot, q[0])
    assert one_valid.tolist() == [True] and one_reason.tolist() == [""]
    with pytest.raises(ValueError, match="q_cmd"):
        trk.visibility(robot, np.zeros((2, 5)))
    with pytest.raises(ValueError, match="target"):
        trk.visibility(robot, q, target="laser")


def test_drift_is_systematic_and_off_by_default(cell):
    robot, trk, *_ = cell
    q = np.repeat(_poses(robot, trk, CUBE[:1]), 40, axis=0)
    cfg = TrackerConfig(drift_range_ppm_per_hour=2.0, seconds_per_point=360.0)  # 4 h run
    drifting = LaserTracker(cfg, trk.T_world_tracker)
    a = drifting.measure(robot, q, None, noise=False)
    b = trk.measure(robot, q, None, noise=False)
    ra, rb = np.linalg.norm(a.points, axis=1), np.linalg.norm(b.points, axis=1)
    assert np.ptp(rb) < 1e-12
    t_h = 360.0 * np.arange(40) / 3600.0
    assert ra - rb == pytest.approx(rb * 2e-6 * t_h, abs=1e-12)


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("distance_mpe_const_m", 0.0),
        ("transverse_mpe_const_m", -1e-6),
        ("distance_mpe_per_m", -1e-6),
        ("mpe_to_sigma", 0.0),
        ("acceptance_angle_deg", 120.0),
    ],
)
def test_bad_config(field, value):
    with pytest.raises(ValueError, match=field):
        TrackerConfig(**{field: value})


def test_bad_input(cell):
    robot, trk, *_ = cell
    with pytest.raises(ValueError, match="q_cmd"):
        trk.measure(robot, np.zeros((3, 5)), np.random.default_rng(0))
    with pytest.raises(ValueError, match="target"):
        trk.measure(robot, np.zeros(6), np.random.default_rng(0), target="nope")
    with pytest.raises(ValueError, match="rng"):
        trk.measure(robot, np.zeros(6), None)
    inside = LaserTracker(T_world_tracker=tf.homogeneous(np.eye(3), [0.3, 0.0, 0.8]))
    with pytest.raises(ValueError, match=r"T_world_tracker.*inside the robot"):
        inside.measure(robot, np.zeros(6), np.random.default_rng(0))
    with pytest.raises(ValueError, match="T_world_tracker"):
        LaserTracker(T_world_tracker=np.diag([1.0, 1, -1, 1]))
    sunk = LaserTracker(T_world_tracker=tf.homogeneous(np.eye(3), [3.0, 0.0, -0.5]))
    with pytest.raises(ValueError, match="below the floor"):
        sunk.measure(robot, np.zeros(6), np.random.default_rng(0))


@pytest.mark.parametrize("elevation_deg", [0.0, 45.0, 70.0])
def test_transverse_noise_is_the_same_in_metres_at_every_elevation(elevation_deg):
    # The azimuth angle's noise is s_t / (r cos(el)): on a steep line of sight the same metric
    # noise is a larger angle. Without the 1/cos(el) the horizontal spread shrinks by cos(el)
    # (0.34 at 70 deg), which a test with near-horizontal sight lines alone cannot see.
    from sim.tracker import readings

    cfg = TrackerConfig()
    r, az, el = 2.5, np.radians(30.0), np.radians(elevation_deg)
    p = r * np.array([[np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)]])
    rng = np.random.default_rng(5)
    n = 20000
    x = readings(cfg, None, p, rng, n, noise=True, start_time_s=0.0)[0] - p[0]
    along = p[0] / r
    e_az = np.array([-np.sin(az), np.cos(az), 0.0])
    e_el = np.cross(along, e_az)
    s_r, s_t = cfg.sigma_range(np.array([r]))[0], cfg.sigma_transverse(np.array([r]))[0]
    band = 4 / np.sqrt(2 * n)  # 4 sigma of a standard deviation estimated from n samples
    assert np.std(x @ along) == pytest.approx(s_r, rel=band)
    assert np.std(x @ e_az) == pytest.approx(s_t, rel=band)
    assert np.std(x @ e_el) == pytest.approx(s_t, rel=band)
