import numpy as np
import pytest

from calib import transforms as tf
from calib.fusion import fuse, to_frame
from calib.uncertainty import chi2_consistency


def test_hand_computed_isotropic_and_diagonal():
    # 1D-like case per axis: x = (a/sa^2 + b/sb^2) / (1/sa^2 + 1/sb^2), var = 1/(1/sa^2+1/sb^2)
    a = np.array([[0.0, 0.0, 0.0]])
    b = np.array([[3.0, 6.0, -3.0]])
    ca = np.diag([1.0, 4.0, 1.0])[None]
    cb = np.diag([2.0, 4.0, 0.5])[None]
    f = fuse([a, b], [ca, cb])
    assert f.points[0] == pytest.approx([1.0, 3.0, -2.0])
    assert np.diag(f.cov[0]) == pytest.approx([2 / 3, 2.0, 1 / 3])
    assert f.n_sources[0] == 2 and f.dof[0] == 3
    # chi2 = sum (x_s - x)^2 / var_s
    chi = (1 / 1 + 4 / 2) + (9 / 4 + 9 / 4) + (4 / 1 + 1 / 0.5)
    assert f.chi2[0] == pytest.approx(chi)


def test_anisotropic_crossed_sensors():
    # tracker-like: tight along x; camera-like: tight along y -> fused tight along both.
    ca = np.diag([1e-12, 1e-10, 1e-10])[None]
    cb = np.diag([1e-10, 1e-12, 1e-10])[None]
    f = fuse([np.zeros((1, 3)), np.ones((1, 3)) * 1e-5], [ca, cb])
    assert np.diag(f.cov[0]) == pytest.approx([1e-12 / 1.01, 1e-12 / 1.01, 0.5e-10])
    assert f.points[0, 0] == pytest.approx(1e-5 / 101)
    assert f.points[0, 1] == pytest.approx(1e-5 * 100 / 101)


def test_never_worse_than_better_input_and_unbiased():
    rng = np.random.default_rng(5)
    n = 3000
    truth = rng.uniform(-1, 1, (n, 3))

    def rand_cov(scale):
        m = rng.normal(size=(n, 3, 3)) * scale
        return m @ np.swapaxes(m, 1, 2) + np.eye(3) * scale**2 * 0.01

    ca, cb = rand_cov(1e-5), rand_cov(3e-5)
    a = truth + np.einsum("nij,nj->ni", np.linalg.cholesky(ca), rng.normal(size=(n, 3)))
    b = truth + np.einsum("nij,nj->ni", np.linalg.cholesky(cb), rng.normal(size=(n, 3)))
    f = fuse([a, b], [ca, cb])
    tr = np.trace(f.cov, axis1=1, axis2=2)
    best = np.minimum(np.trace(ca, axis1=1, axis2=2), np.trace(cb, axis1=1, axis2=2))
    assert np.all(tr <= best * (1 + 1e-12))
    # Loewner order: Ca - P is positive semidefinite
    assert np.all(np.linalg.eigvalsh(ca - f.cov) > -1e-22)
    _, p, ok = chi2_consistency(f.points - truth, f.cov)
    assert ok, p


def test_single_source_points_keep_their_values_and_missing_stays_missing():
    a = np.array([[1.0, 2, 3], [np.nan, np.nan, np.nan], [np.nan] * 3])
    b = np.array([[1.1, 2, 3], [4.0, 5, 6], [np.nan] * 3])
    ca = np.repeat(np.eye(3)[None], 3, 0)
    ca[1:] = np.nan
    cb = np.repeat(2 * np.eye(3)[None], 3, 0)
    cb[2] = np.nan
    f = fuse([a, b], [ca, cb])
    assert f.valid.tolist() == [True, True, False]
    assert f.points[1] == pytest.approx([4, 5, 6])
    assert f.cov[1] == pytest.approx(2 * np.eye(3))
    assert f.sources.tolist() == [[True, True], [False, True], [False, False]]
    assert np.all(np.isnan(f.points[2]))


def test_to_frame_then_fuse():
    t = tf.homogeneous(tf.rot_z(0.7), [1.0, 2.0, 3.0])
    p = np.array([[0.1, 0.2, 0.3]])
    c = np.diag([1.0, 2.0, 3.0])[None]
    q, cq = to_frame(p, c, t)
    assert q[0] == pytest.approx(tf.apply(t, p[0]))
    assert np.trace(cq[0]) == pytest.approx(6.0)


def test_bad_input():
    with pytest.raises(ValueError, match="points\\[1\\]"):
        fuse([np.zeros((2, 3)), np.zeros((3, 3))], [np.tile(np.eye(3), (2, 1, 1))] * 2)
    with pytest.raises(ValueError, match="positive definite"):
        fuse([np.zeros((1, 3))], [-np.eye(3)[None]])
    with pytest.raises(ValueError, match="marked valid"):
        fuse([np.full((1, 3), np.nan)], [np.eye(3)[None]], valid=[np.array([True])])


def test_refuses_mixed_frames():
    p = [np.zeros((1, 3)), np.zeros((1, 3))]
    c = [np.eye(3)[None], np.eye(3)[None]]
    with pytest.raises(ValueError, match="frame 'camera_rig'"):
        fuse(p, c, frames=["tracker", "camera_rig"])
    assert fuse(p, c, frames=["base", "base"]).valid[0]
