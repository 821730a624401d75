"""Tests of calib.validation (held-out errors, ISO 9283) and calib.compensation."""

from __future__ import annotations

import numpy as np
import pytest

from calib.compensation import compensate
from calib.identification import hayati_model, identify
from calib.io.dataset import Dataset
from calib.validation import held_out_errors, iso9283_accuracy, prediction_errors
from models.kr5_arc import JOINT_LIMITS, SMR_OFFSET, nominal_model

LO, HI = JOINT_LIMITS.T


def test_prediction_errors_statistics():
    pred = np.zeros((4, 3))
    meas = np.array([[3e-3, 0, 0], [0, 4e-3, 0], [0, 0, -1e-3], [3e-3, 4e-3, 0]])
    e = prediction_errors(pred, meas)
    norms = np.array([3, 4, 1, 5.0])
    assert e.rms_mm == pytest.approx(np.sqrt(np.mean(norms**2)))
    assert e.mean_mm == pytest.approx(norms.mean()) and e.max_mm == pytest.approx(5.0)
    np.testing.assert_allclose(e.per_axis_mean_mm, [1.5, 2.0, -0.25])
    np.testing.assert_allclose(e.per_axis_max_mm, [3, 4, 1])
    np.testing.assert_allclose(e.per_axis_rms_mm, np.sqrt(np.mean((meas * 1e3) ** 2, axis=0)))
    assert "RMS" in e.summary() and "mm" in e.summary()
    with pytest.raises(ValueError, match=r"\(N, 3\)"):
        prediction_errors(np.zeros((3, 3)), np.zeros((4, 3)))
    with pytest.raises(ValueError, match="NaN"):
        prediction_errors(np.full((2, 3), np.nan), np.zeros((2, 3)))


def test_iso9283_ap_rp():
    rng = np.random.default_rng(0)
    c = rng.uniform(-1, 1, (5, 3))
    bias = np.array([0.1e-3, -0.2e-3, 0.05e-3])
    att = c[:, None, :] + bias + rng.normal(0, 10e-6, (5, 30, 3))
    res = iso9283_accuracy(c, att)
    bary = att.mean(axis=1)
    np.testing.assert_allclose(res.ap_mm, np.linalg.norm(bary - c, axis=1) * 1e3)
    assert res.ap_mean_mm == pytest.approx(np.linalg.norm(bias) * 1e3, rel=0.05)
    lj = np.linalg.norm(att - bary[:, None], axis=2)
    rp = lj.mean(1) + 3 * np.sqrt(np.sum((lj - lj.mean(1, keepdims=True)) ** 2, 1) / 29)
    np.testing.assert_allclose(res.rp_mm, rp * 1e3)
    one = iso9283_accuracy(c, c + bias)
    assert np.all(np.isnan(one.rp_mm)) and "AP max" in one.summary()
    with pytest.raises(ValueError, match="commanded"):
        iso9283_accuracy(c, att[:3])


def test_compensation_reaches_targets_on_true_robot():
    """Identify from noise-free data, compensate, command the truth: it hits the targets."""
    rng = np.random.default_rng(4)
    nom = nominal_model()
    delta = np.zeros(36)
    d = np.zeros((6, 5))
    d[:, [1, 2]] = rng.normal(0, 0.3e-3, (6, 2))
    d[:, [0, 3]] = rng.normal(0, np.radians(0.03), (6, 2))
    d[1, 1] = 0.0
    d[1, 4] = rng.normal(0, np.radians(0.02))
    d[5] = 0.0
    delta[:30] = d.ravel()
    truth = hayati_model(nom).perturbed(delta)
    q = LO + (HI - LO) * rng.uniform(0.2, 0.8, (60, 6))
    res = identify(Dataset(q=q, points=truth.point(q, SMR_OFFSET), target_offset=SMR_OFFSET), nom)
    targets = nom.point(LO + (HI - LO) * rng.uniform(0.3, 0.7, (20, 6)), SMR_OFFSET)
    q_nom = compensate(nom, targets, SMR_OFFSET, seed=0.5 * (LO + HI)).q
    comp = compensate(res, targets, seed=q_nom)
    assert np.all(comp.converged) and np.max(comp.position_error_m) < 1e-8
    before = iso9283_accuracy(targets, truth.point(q_nom, SMR_OFFSET))
    after = iso9283_accuracy(targets, truth.point(comp.q, SMR_OFFSET))
    assert before.ap_max_mm > 0.1
    assert after.ap_max_mm < 1e-5
    assert np.max(np.abs(comp.correction_rad)) > 0 and "compensation of 20" in comp.summary()
    he = held_out_errors(res, q, truth.point(q, SMR_OFFSET))
    assert he.rms_mm < 1e-6
    with pytest.raises(ValueError, match="target_offset"):
        compensate(nom, targets)
