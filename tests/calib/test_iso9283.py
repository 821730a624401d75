import math

import numpy as np
import pytest

from calib import transforms as tf
from calib.errors import CalibError
from calib.iso9283 import (
    ISO_CYCLES,
    ISO9283Error,
    cube_test_points,
    evaluate,
    pose_accuracy,
    pose_repeatability,
)

CENTRE = np.array([0.8, -0.1, 0.5])
EDGE = 0.3


def test_cube_points_follow_the_standard():
    p = cube_test_points(CENTRE, EDGE)
    assert p.shape == (5, 3)
    np.testing.assert_allclose(p[0], CENTRE, atol=1e-15)
    # Corners of the diagonal plane through the edges {y=0,z=0} and {y=L,z=L}.
    lo = CENTRE - EDGE / 2
    corners = lo + EDGE * np.array([[0, 0, 0], [1, 0, 0], [1, 1, 1], [0, 1, 1]])
    diagonal = EDGE * math.sqrt(3.0)
    for k in range(4):
        opposite = corners[(k + 2) % 4]
        # On the diagonal from its corner, at 10 % of the diagonal's length.
        np.testing.assert_allclose(np.linalg.norm(p[k + 1] - corners[k]), 0.1 * diagonal, 1e-12)
        np.testing.assert_allclose(
            np.linalg.norm(p[k + 1] - corners[k]) + np.linalg.norm(opposite - p[k + 1]),
            diagonal,
            rtol=1e-12,
        )
    # All five in the diagonal plane y - z = const.
    d = (p[:, 1] - lo[1]) - (p[:, 2] - lo[2])
    np.testing.assert_allclose(d, 0.0, atol=1e-15)


def test_cube_points_rotate_with_the_cube():
    r = tf.rotvec_to_matrix([0.0, 0.0, 0.7])
    p = cube_test_points(CENTRE, EDGE, r)
    q = cube_test_points(np.zeros(3), EDGE)
    np.testing.assert_allclose(p, CENTRE + q @ r.T, atol=1e-15)


def _paired(distances, rng):
    """Points at exactly the given distances from their barycentre (origin): +-v pairs."""
    v = rng.standard_normal((len(distances), 3))
    v *= (np.asarray(distances) / np.linalg.norm(v, axis=1))[:, None]
    return np.vstack([v, -v])


def test_accuracy_and_repeatability_of_known_data():
    rng = np.random.default_rng(1)
    r = rng.uniform(10e-6, 50e-6, 15)
    bias = np.array([0.12e-3, -0.05e-3, 0.3e-3])
    commanded = np.array([0.9, 0.1, 0.7])
    attained = commanded + bias + _paired(r, rng)
    ap, ap_xyz = pose_accuracy(attained, commanded)
    np.testing.assert_allclose(ap_xyz, bias, rtol=0, atol=1e-15)
    np.testing.assert_allclose(ap, math.sqrt(sum(b * b for b in bias)), rtol=1e-12)
    # Distances: each r twice; l_bar + 3 S_l with the n - 1 standard deviation.
    dist = np.concatenate([r, r])
    mean = sum(dist) / 30
    s_l = math.sqrt(sum((d - mean) ** 2 for d in dist) / 29)
    np.testing.assert_allclose(pose_repeatability(attained), mean + 3 * s_l, rtol=1e-10)


def test_repeatability_of_isotropic_normal_scatter():
    # l/sigma ~ chi(3): mean 2 sqrt(2/pi), variance 3 - 8/pi. 20000 cycles: ~0.4 % spread.
    sigma = 10e-6
    x = np.random.default_rng(7).standard_normal((20000, 3)) * sigma
    expected = sigma * (2 * math.sqrt(2 / math.pi) + 3 * math.sqrt(3 - 8 / math.pi))
    assert pose_repeatability(x) == pytest.approx(expected, rel=0.015)


def test_evaluate_per_pose():
    rng = np.random.default_rng(3)
    commanded = cube_test_points(CENTRE, EDGE)
    bias = rng.standard_normal((5, 3)) * 1e-4
    scatter = np.stack([_paired(rng.uniform(5e-6, 30e-6, 15), rng) for _ in range(5)], axis=1)
    attained = commanded + bias + scatter
    res = evaluate(attained, commanded)
    assert res.names == ("P1", "P2", "P3", "P4", "P5")
    assert res.n_cycles == ISO_CYCLES and res.warnings == ()
    np.testing.assert_allclose(res.ap_xyz_m, bias, atol=1e-15)
    np.testing.assert_allclose(res.ap_m, np.linalg.norm(bias, axis=1), rtol=0, atol=1e-14)
    for k in range(5):
        assert res.rp_m[k] == pose_repeatability(attained[:, k])
    np.testing.assert_allclose(res.barycentre_m, commanded + bias, atol=1e-15)
    assert "P5" in res.summary_mm()


def test_evaluate_warns_off_the_standard_cycle_count():
    x = np.zeros((10, 2, 3)) + np.random.default_rng(0).standard_normal((10, 2, 3)) * 1e-5
    res = evaluate(x, np.zeros((2, 3)))
    assert len(res.warnings) == 1 and "30" in res.warnings[0]


@pytest.mark.parametrize(
    "call",
    [
        lambda: evaluate(np.zeros((30, 5, 3)), np.zeros((4, 3))),
        lambda: evaluate(np.zeros((30, 5, 2)), np.zeros((5, 2))),
        lambda: pose_repeatability(np.zeros((1, 3))),
        lambda: pose_accuracy(np.full((3, 3), np.nan), np.zeros(3)),
        lambda: cube_test_points(CENTRE, -1.0),
        lambda: cube_test_points(CENTRE, EDGE, np.ones((3, 3))),
    ],
)
def test_bad_input_is_rejected(call):
    with pytest.raises(ISO9283Error) as info:
        call()
    assert isinstance(info.value, CalibError) and isinstance(info.value, ValueError)


def test_ap_and_rp_are_taken_from_the_barycentre_not_the_median():
    # Skewed cycles: three at the commanded point, two off it. The barycentre is the mean
    # (3, 1.2, -1.8) um; the median would be (0, 0, 0) and give AP = 0.
    commanded = np.array([1.0, 2.0, 3.0])
    off_um = np.array([[0, 0, 0], [0, 0, 0], [0, 0, 0], [3, 0, 0], [12, 6, -9]], dtype=float)
    attained = commanded + off_um * 1e-6
    bary_um = np.array([3.0, 1.2, -1.8])
    ap, ap_xyz = pose_accuracy(attained, commanded)
    np.testing.assert_allclose(ap_xyz, bary_um * 1e-6, rtol=1e-9, atol=0)
    assert ap == pytest.approx(math.sqrt(9.0 + 1.44 + 3.24) * 1e-6, rel=1e-9)
    # l_j about the barycentre, by hand: |(-3, -1.2, 1.8)| three times, |(0, -1.2, 1.8)|,
    # |(9, 4.8, -7.2)|; RP = l_bar + 3 S_l (n - 1)
    dist = [math.sqrt(13.68)] * 3 + [math.sqrt(4.68), math.sqrt(81 + 23.04 + 51.84)]
    mean = sum(dist) / 5
    s_l = math.sqrt(sum((d - mean) ** 2 for d in dist) / 4)
    assert pose_repeatability(attained) == pytest.approx((mean + 3 * s_l) * 1e-6, rel=1e-9)
    res = evaluate(attained[:, None], commanded[None])
    np.testing.assert_allclose(res.barycentre_m[0], commanded + bary_um * 1e-6, rtol=0, atol=1e-15)
    assert res.ap_m[0] == pytest.approx(ap, rel=1e-12)
    assert res.rp_m[0] == pytest.approx((mean + 3 * s_l) * 1e-6, rel=1e-9)
