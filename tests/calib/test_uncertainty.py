import numpy as np
import pytest

from calib import transforms as tf
from calib.uncertainty import (
    angular_to_cartesian_cov,
    beam_frame,
    chi2_consistency,
    covariance_along_across,
    spherical_to_cartesian_cov,
    transform_covariance,
)


def _sample_spherical(rng, p, s_r, s_az, s_el, n):
    """Monte Carlo through the exact nonlinear spherical model (angles in rad)."""
    r = np.linalg.norm(p)
    az = np.arctan2(p[1], p[0])
    el = np.arcsin(p[2] / r)
    rr = r + rng.normal(0, s_r, n)
    aa = az + rng.normal(0, s_az, n)
    ee = el + rng.normal(0, s_el, n)
    return np.stack(
        [rr * np.cos(ee) * np.cos(aa), rr * np.cos(ee) * np.sin(aa), rr * np.sin(ee)], 1
    )


@pytest.mark.parametrize("p", [[2.0, 0.5, -0.3], [-0.4, 1.2, 0.9], [6.0, -3.0, 1.0]])
def test_angular_cov_matches_monte_carlo(p):
    rng = np.random.default_rng(3)
    p = np.array(p)
    s_r, s_az, s_el = 8e-6, 5e-6, 7e-6
    samples = _sample_spherical(rng, p, s_r, s_az, s_el, 20000)
    cov = angular_to_cartesian_cov(p, s_r, s_az, s_el)
    emp = np.cov(samples.T)
    assert np.trace(emp) == pytest.approx(np.trace(cov), rel=0.05)
    _, pval, ok = chi2_consistency(samples - p, cov)
    assert ok, pval


def test_metric_cov_eigenstructure():
    p = np.array([[2.0, 1.0, 0.5], [0.0, 0.0, 3.0]])  # second: beam straight up (pole)
    cov = spherical_to_cartesian_cov(p, 5e-6, 17e-6)
    for k in range(2):
        u = p[k] / np.linalg.norm(p[k])
        assert u @ cov[k] @ u == pytest.approx(25e-12, rel=1e-12)
        w = np.linalg.eigvalsh(cov[k])
        assert w == pytest.approx([25e-12, 289e-12, 289e-12], rel=1e-9)
    along, across = covariance_along_across(cov, p)
    assert along == pytest.approx([5e-6, 5e-6])
    assert across == pytest.approx([17e-6, 17e-6])


def test_beam_frame_right_handed():
    r, u, e1, e2 = beam_frame(np.array([[1.0, 2.0, 3.0], [0.0, 0.0, -2.0]]))
    assert r == pytest.approx([np.sqrt(14), 2.0])
    for k in range(2):
        m = np.stack([u[k], e1[k], e2[k]], 1)
        assert m.T @ m == pytest.approx(np.eye(3), abs=1e-12)
        assert np.linalg.det(m) == pytest.approx(1.0)


def test_transform_covariance_matches_samples():
    rng = np.random.default_rng(0)
    c = spherical_to_cartesian_cov([1.0, 2.0, 0.3], 3e-6, 9e-6)
    t = tf.homogeneous(tf.rot_z(1.1) @ tf.rot_x(0.4), [1.0, -2.0, 0.5])
    s = rng.multivariate_normal(np.zeros(3), c, 5000)
    out = transform_covariance(c, t)
    assert out == pytest.approx(t[:3, :3] @ c @ t[:3, :3].T)
    _, _, ok = chi2_consistency(s @ t[:3, :3].T, out)
    assert ok


def test_chi2_detects_wrong_covariance():
    rng = np.random.default_rng(1)
    c = np.diag([1.0, 2.0, 3.0]) * 1e-10
    s = rng.multivariate_normal(np.zeros(3), c, 3000)
    assert chi2_consistency(s, c)[2]
    assert not chi2_consistency(s, 0.8 * c)[2]


@pytest.mark.parametrize(
    ("args", "word"),
    [
        (([1.0, 0, 0], 0.0, 1e-6), "sigma_range"),
        (([1.0, 0, 0], 1e-6, -1e-6), "sigma_transverse"),
        (([[1.0, 0]], 1e-6, 1e-6), "points"),
        (([0.0, 0, 0], 1e-6, 1e-6), "origin"),
        (([np.nan, 0, 0], 1e-6, 1e-6), "NaN"),
    ],
)
def test_bad_input(args, word):
    with pytest.raises(ValueError, match=word):
        spherical_to_cartesian_cov(*args)
