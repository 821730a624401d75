"""The evaluation's statistics: a missed point is left out, never counted as zero error."""

from __future__ import annotations

import math

import numpy as np
import pytest

from scenarios.pipeline.evaluation import Evaluation


def _evaluation(err_sensor_m: list[float]) -> Evaluation:
    n = len(err_sensor_m)
    err = np.array(err_sensor_m)
    measured = np.zeros((n, 3))
    measured[~np.isfinite(err)] = np.nan
    return Evaluation(
        q=np.zeros((n, 6)),
        measured_base=measured,
        truth_base=np.zeros((n, 3)),
        err_sensor=err,
        err_true=np.array([0.002] * n),
        err_noise_free=np.array([0.004] * n),
        ik_failures=0,
    )


def test_missed_points_are_left_out_of_rms_mean_and_max():
    stats = _evaluation([0.001, math.nan, 0.003, math.nan]).stats()
    assert stats["n_measured"] == 2
    assert stats["rms_mm"] == pytest.approx(math.sqrt((1.0 + 9.0) / 2))  # not sqrt(10 / 4)
    assert stats["mean_error_mm"] == pytest.approx(2.0)  # not 1.0
    assert stats["max_mm"] == pytest.approx(3.0)
    assert stats["true_rms_mm"] == pytest.approx(2.0)  # every true error is there
    assert stats["world_mean_mm"] == pytest.approx(4.0)


def test_no_measured_point_gives_no_figure_rather_than_zero():
    stats = _evaluation([math.nan, math.nan]).stats()
    assert stats["n_measured"] == 0
    assert stats["rms_mm"] is None and stats["mean_error_mm"] is None and stats["max_mm"] is None
