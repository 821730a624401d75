"""The single-call fast paths of calib.registration give bit-for-bit the generic code's answers.

The speed-ups (direct LAPACK gufuncs, centroid from the finiteness check, trusted result
construction, reuse of the cross-covariance) must not change any number or any error.
"""

import dataclasses
import warnings

import numpy as np
import pytest

from calib.registration import Registration, _checks, _vec, register


@pytest.fixture(scope="module")
def rng():
    return np.random.default_rng(20261212)


def test_linalg_helpers_match_numpy_bitwise(rng):
    for _ in range(50):
        scale = 10.0 ** rng.uniform(-12, 12)
        h = rng.normal(size=(3, 3)) * scale
        for x, y in zip(_vec.svd(h), np.linalg.svd(h), strict=True):
            assert np.array_equal(x, y)
        hb = rng.normal(size=(7, 3, 3)) * scale
        for x, y in zip(_vec.svd(hb), np.linalg.svd(hb), strict=True):
            assert np.array_equal(x, y)
        m = rng.normal(size=(4, 4)) * scale
        m = m + m.T
        for x, y in zip(_vec.eigh(m), np.linalg.eigh(m), strict=True):
            assert np.array_equal(x, y)
        ms = rng.normal(size=(4, 3, 3)) * scale
        ms = ms + np.swapaxes(ms, -1, -2)
        assert np.array_equal(_vec.eigvalsh(ms), np.linalg.eigvalsh(ms))
        b = rng.normal(size=3)
        assert np.array_equal(_vec.solve(h, b), np.linalg.solve(h, b))
        bm = rng.normal(size=(3, 3))
        assert np.array_equal(_vec.solve(h, bm), np.linalg.solve(h, bm))


def test_linalg_helpers_raise_like_numpy():
    singular = np.zeros((3, 3))
    with pytest.raises(np.linalg.LinAlgError):
        _vec.solve(singular, np.ones(3))
    with pytest.raises(np.linalg.LinAlgError):
        _vec.solve(singular, np.eye(3))
    bad = np.full((3, 3), np.inf)
    with pytest.raises(np.linalg.LinAlgError):
        _vec.svd(bad)
    with pytest.raises(np.linalg.LinAlgError):
        _vec.eigh(np.full((4, 4), np.nan))
    with pytest.raises(np.linalg.LinAlgError):
        _vec.eigvalsh(np.full((3, 3), np.nan))


def test_points_and_centroid_matches_as_points(rng):
    for n in (3, 5, 80, 1001):
        p = rng.normal(size=(n, 3)) * 10.0 ** rng.uniform(-6, 6)
        q, c = _checks.points_and_centroid("source", p)
        assert np.array_equal(q, _checks.as_points("source", p))
        assert np.array_equal(c, p.mean(axis=0))
    lst = [[0.0, 1.0, 2.0], [3.0, 4.0, 5.0], [6.0, 7.0, 9.0]]
    q, c = _checks.points_and_centroid("target", lst)
    assert q.dtype == np.float64 and np.array_equal(c, np.mean(lst, axis=0))
    # Huge but finite coordinates whose column sums overflow still pass, as with as_points.
    huge = np.array([[1e308, 0.0, 0.0], [1e308, 1.0, 0.0], [0.0, 0.0, 1.0]])
    with np.errstate(over="ignore"):
        q, c = _checks.points_and_centroid("source", huge)
        assert np.array_equal(c, huge.mean(axis=0))


@pytest.mark.parametrize(
    "bad",
    [
        np.zeros((2, 3)),
        np.zeros((4, 2)),
        np.zeros((2, 4, 3)),
        "abc",
        np.array([[0.0, 1.0, 2.0], [np.nan, 0.0, 0.0], [1.0, np.inf, 0.0], [1.0, 2.0, 3.0]]),
        np.array([[np.inf, 1.0, 2.0], [-np.inf, 0.0, 0.0], [1.0, 1.0, 0.0]]),
    ],
)
def test_points_and_centroid_errors_identical(bad):
    with pytest.raises(ValueError) as fast:
        _checks.points_and_centroid("source", bad)
    with pytest.raises(ValueError) as ref:
        _checks.as_points("source", bad)
    assert str(fast.value) == str(ref.value)


def test_trusted_construction_equals_dataclass_constructor(rng):
    p = rng.normal(size=(10, 3))
    reg = register(p, p + 1.0, "svd")
    fields = {f.name: getattr(reg, f.name) for f in dataclasses.fields(Registration)}
    ref = Registration(**fields)
    assert list(vars(reg)) == list(vars(ref))
    for name in fields:
        x, y = getattr(reg, name), getattr(ref, name)
        assert type(x) is type(y)
        if isinstance(x, np.ndarray):
            assert np.array_equal(x, y)
        else:
            assert x == y
    with pytest.raises(dataclasses.FrozenInstanceError):
        reg.rms = 0.0  # type: ignore[misc]
    with pytest.raises(TypeError):
        reg.details["x"] = 1  # type: ignore[index]


def test_points_and_centroid_warns_only_where_mean_would():
    bad = np.array([[np.inf, 1.0, 2.0], [-np.inf, 0.0, 0.0], [1.0, 1.0, 0.0]])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(ValueError, match="NaN or inf"):
            _checks.points_and_centroid("source", bad)
    huge = np.array([[1e308, 0.0, 0.0], [1e308, 1.0, 0.0], [0.0, 0.0, 1.0]])
    with pytest.warns(RuntimeWarning, match="overflow"):
        huge.mean(axis=0)
    with pytest.warns(RuntimeWarning, match="overflow"):
        _checks.points_and_centroid("source", huge)
