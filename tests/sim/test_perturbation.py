import math

import numpy as np
import pytest

from calib import transforms as tf
from models.kr5_arc import nominal_model
from sim.robot import Perturbation, PerturbationConfig

N_DRAWS = 2000


def draws(config, seed=11, n=N_DRAWS):
    rng = np.random.default_rng(seed)
    return [Perturbation.draw(config, rng) for _ in range(n)]


def test_defaults_are_the_issue_magnitudes():
    c = PerturbationConfig()
    assert c.link_translation_std_m == 0.2e-3
    assert c.link_rotation_std_rad == pytest.approx(math.radians(0.02))
    assert c.joint_offset_std_rad == pytest.approx(math.radians(0.02))
    assert c.fixture_std_m == 0.2e-3
    assert c.dh_expressible_only is False


@pytest.mark.parametrize(
    "field",
    ["link_translation_std_m", "link_rotation_std_rad", "joint_offset_std_rad", "fixture_std_m"],
)
@pytest.mark.parametrize("value", [-1e-6, float("nan"), float("inf"), "big"])
def test_bad_magnitudes_name_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        PerturbationConfig(**{field: value})


def test_bad_flag_and_rng():
    with pytest.raises(ValueError, match="dh_expressible_only"):
        PerturbationConfig(dh_expressible_only="yes")
    with pytest.raises(ValueError, match="rng"):
        Perturbation.draw(PerturbationConfig(), 42)
    with pytest.raises(ValueError, match="config"):
        Perturbation.draw({"fixture_std_m": 1e-3}, np.random.default_rng(0))


def test_bad_perturbation_arrays_name_the_field():
    with pytest.raises(ValueError, match="link_errors"):
        Perturbation(link_errors=np.zeros((6, 5)))
    with pytest.raises(ValueError, match="joint_offsets"):
        Perturbation(joint_offsets=[0.0] * 5)
    with pytest.raises(ValueError, match="fixture_offset"):
        Perturbation(fixture_offset=[0.0, np.nan, 0.0])
    with pytest.raises(ValueError, match="dh_delta"):
        Perturbation(dh_delta=np.zeros((6, 3)))
    with pytest.raises(ValueError, match="link_errors"):
        Perturbation(link_errors=np.ones((6, 6)), dh_expressible=True)


@pytest.mark.parametrize("dh_only", [False, True])
def test_same_seed_bit_identical_other_seed_different(dh_only):
    config = PerturbationConfig(dh_expressible_only=dh_only)
    a = Perturbation.draw(config, np.random.default_rng(123))
    b = Perturbation.draw(config, np.random.default_rng(123))
    c = Perturbation.draw(config, np.random.default_rng(124))
    for name in ("link_errors", "joint_offsets", "fixture_offset", "dh_delta"):
        x, y = getattr(a, name), getattr(b, name)
        assert x.tobytes() == y.tobytes(), name
    assert not np.array_equal(a.joint_offsets, c.joint_offsets)
    assert not np.array_equal(a.fixture_offset, c.fixture_offset)


def _check_std(samples, sigma, label):
    """Sample std within 5 standard errors (SE of s/sigma is 1/sqrt(2 n)); mean within 5 SE."""
    n = samples.shape[0]
    s = samples.std(axis=0, ddof=1)
    m = samples.mean(axis=0)
    assert np.all(np.abs(s / sigma - 1.0) < 5.0 / np.sqrt(2 * n)), (label, s / sigma)
    assert np.all(np.abs(m) < 5.0 * sigma / np.sqrt(n)), (label, m / sigma)


def test_sample_statistics_match_configured_magnitudes():
    config = PerturbationConfig(
        link_translation_std_m=0.3e-3,
        link_rotation_std_rad=math.radians(0.05),
        joint_offset_std_rad=math.radians(0.01),
        fixture_std_m=0.1e-3,
    )
    ps = draws(config)
    links = np.stack([p.link_errors for p in ps])  # (n, 6, 6)
    _check_std(links[:, :, :3].reshape(N_DRAWS, -1), config.link_rotation_std_rad, "rotation")
    _check_std(links[:, :, 3:].reshape(N_DRAWS, -1), config.link_translation_std_m, "translation")
    _check_std(np.stack([p.joint_offsets for p in ps]), config.joint_offset_std_rad, "offsets")
    _check_std(np.stack([p.fixture_offset for p in ps]), config.fixture_std_m, "fixture")
    # pooled: tighter, 18 x 2000 values per kind
    pooled = links[:, :, :3].ravel()
    assert abs(pooled.std() / config.link_rotation_std_rad - 1) < 4 / np.sqrt(2 * pooled.size)
    # independent components: all pairwise correlations small
    flat = np.concatenate(
        [
            links.reshape(N_DRAWS, -1)
            / np.repeat(
                [[config.link_rotation_std_rad] * 3 + [config.link_translation_std_m] * 3], 6, 0
            ).ravel(),
            np.stack([p.joint_offsets for p in ps]) / config.joint_offset_std_rad,
            np.stack([p.fixture_offset for p in ps]) / config.fixture_std_m,
        ],
        axis=1,
    )
    corr = np.corrcoef(flat.T)
    off = corr[~np.eye(corr.shape[0], dtype=bool)]
    assert np.max(np.abs(off)) < 5.0 / np.sqrt(N_DRAWS)
    # the D-H deltas stay zero in full 6-DOF mode
    assert all(not np.any(p.dh_delta) for p in ps)


def test_dh_mode_statistics():
    config = PerturbationConfig(dh_expressible_only=True)
    ps = draws(config, seed=5)
    dh = np.stack([p.dh_delta for p in ps])  # (n, 6, 4)
    _check_std(dh[:, :, [0, 3]].reshape(N_DRAWS, -1), config.link_rotation_std_rad, "theta/alpha")
    _check_std(dh[:, :, [1, 2]].reshape(N_DRAWS, -1), config.link_translation_std_m, "d/a")
    assert all(not np.any(p.link_errors) and p.dh_expressible for p in ps)


def test_zero_config_draws_zero():
    p = Perturbation.draw(PerturbationConfig.none(), np.random.default_rng(0))
    for name in ("link_errors", "joint_offsets", "fixture_offset", "dh_delta"):
        assert not np.any(getattr(p, name))


def test_link_fixed_transforms_compose_error_on_the_right():
    nominal = nominal_model()
    p = Perturbation.draw(PerturbationConfig(), np.random.default_rng(3))
    fixed = p.link_fixed_transforms(nominal)
    q = np.random.default_rng(4).uniform(-1, 1, (50, 6))
    nom_links = nominal.link_transforms(q + p.joint_offsets)  # (N, 6, 4, 4)
    e = tf.homogeneous(tf.rotvec_to_matrix(p.link_errors[:, :3]), p.link_errors[:, 3:])
    expected = nom_links @ e
    # A_i_true(q_i) = Rz(q_i) @ L_i
    rz = tf.homogeneous(tf.rot_z(q.ravel())).reshape(q.shape + (4, 4))
    np.testing.assert_allclose(rz @ fixed, expected, atol=1e-14)


def test_true_dh_model_only_when_expressible():
    nominal = nominal_model()
    full = Perturbation.draw(PerturbationConfig(), np.random.default_rng(1))
    with pytest.raises(ValueError, match="dh_expressible_only"):
        full.true_dh_model(nominal)
    dh = Perturbation.draw(PerturbationConfig(dh_expressible_only=True), np.random.default_rng(1))
    model = dh.true_dh_model(nominal)
    np.testing.assert_allclose(
        model.dh[:, 0], nominal.dh[:, 0] + dh.dh_delta[:, 0] + dh.joint_offsets
    )
    np.testing.assert_allclose(model.dh[:, 1:], nominal.dh[:, 1:] + dh.dh_delta[:, 1:])
    # the zero perturbation is expressible too
    np.testing.assert_array_equal(Perturbation.zero().true_dh_model(nominal).dh, nominal.dh)


def test_summary_mentions_units():
    text = Perturbation.draw(PerturbationConfig(), np.random.default_rng(0)).summary_mm_deg()
    assert "[deg]" in text and "[mm]" in text
