"""characteristic_line's default lines: the cube's space diagonals, whatever the unit and pose."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from calib.registration import register
from calib.registration.characteristic_line import default_lines


def _grid(nx, ny, nz, edge=0.2):
    """x fastest, then y, then z (the cube scenario's 4 x 4 x 5 ordering)."""
    axes = [np.linspace(0.0, edge, k) for k in (nx, ny, nz)]
    z, y, x = np.meshgrid(axes[2], axes[1], axes[0], indexing="ij")
    return np.stack([x.ravel(), y.ravel(), z.ravel()], -1)


@pytest.mark.parametrize(
    ("shape", "expected"),
    [
        ((2, 2, 2), ((0, 7), (1, 6))),
        ((4, 4, 5), ((0, 79), (3, 76))),
        ((5, 5, 5), ((0, 124), (4, 120))),
    ],
)
def test_default_lines_are_cube_space_diagonals_in_any_pose_and_unit(shape, expected):
    p = _grid(*shape)
    diag = np.linalg.norm(np.ptp(p, axis=0))
    for (i, j) in expected:  # the expected pairs are space diagonals of the cube
        assert np.linalg.norm(p[j] - p[i]) == pytest.approx(diag, rel=1e-12)
    rng = np.random.default_rng(5)
    for k in range(60):
        r = Rotation.random(random_state=int(rng.integers(2**31))).as_matrix()
        scale = 10.0 ** rng.uniform(-6, 6)
        ps = p * scale  # the same cube in another unit
        q = ps @ r.T + rng.normal(size=3) * scale
        assert default_lines(ps - ps.mean(axis=0)) == expected, (k, scale)
        assert default_lines(q - q.mean(axis=0)) == expected, (k, scale)
        reg = register(ps, q, "characteristic_line")
        assert reg.details["lines"] == expected
        assert np.abs(reg.rotation - r).max() < 1e-10


@pytest.mark.parametrize("shape", [(2, 2, 2), (4, 4, 5), (5, 5, 5)])
def test_noisy_cube_lines_are_two_space_diagonals_with_either_frame(shape):
    # register hands default_lines the cross-covariance's U as the frame; with 10 um noise on a
    # 200 mm cube it must still take two different space diagonals, the same as the scatter's
    # own eigenvectors give.
    p0 = _grid(*shape) + np.array([0.9, 0.03, 0.875])
    diag = np.linalg.norm(np.ptp(p0, axis=0))
    rng = np.random.default_rng(9)
    for _ in range(100):
        r = Rotation.random(random_state=int(rng.integers(2**31))).as_matrix()
        p = p0 + rng.normal(0.0, 1e-5, p0.shape)
        q = p0 @ r.T + rng.normal(size=3) + rng.normal(0.0, 1e-5, p0.shape)
        lines = register(p, q, "characteristic_line").details["lines"]
        assert lines == default_lines(p - p.mean(axis=0))
        assert set(lines[0]) != set(lines[1])
        for i, j in lines:
            assert np.linalg.norm(p0[j] - p0[i]) == pytest.approx(diag, rel=1e-12)
