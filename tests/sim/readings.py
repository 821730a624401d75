"""Statistical checks shared by the sensor tests (tracker, camera rig)."""

import numpy as np
import pytest

from calib.uncertainty import chi2_consistency


def assert_readings_follow(errors: np.ndarray, cov: np.ndarray) -> None:
    """Single readings' errors ``(K, 3)`` (m) have the covariance ``cov`` ``(3, 3)`` (m^2).

    Total variance within 5 % of ``trace(cov)`` and the chi-square consistency test passes.
    """
    assert np.trace(np.cov(errors.T)) == pytest.approx(np.trace(cov), rel=0.05)
    _, p, ok = chi2_consistency(errors, cov)
    assert ok, p
