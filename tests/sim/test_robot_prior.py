"""The robot's prior at the nominal points: the error the cells' robots actually have."""

from __future__ import annotations

import numpy as np

from models.kr5_arc import axes_to_q
from sim.cell import CellConfig, build_cell, nominal_point_errors

Q = np.stack([axes_to_q([a, -85.0, 95.0, 0.0, 50.0, 10.0]) for a in (-20.0, 0.0, 20.0)])


def test_prior_matches_the_mean_square_error_of_drawn_cells() -> None:
    cfg = CellConfig()
    prior = nominal_point_errors(cfg, Q, draws=64)
    assert prior["smr"].shape == (64, 3, 3)
    assert nominal_point_errors(cfg, Q, draws=64)["smr"] is prior["smr"]  # cached
    cells = []
    for seed in range(40):
        cell = build_cell(cfg, seed)
        cell.visit(Q)
        true = cell.robot.target_positions(Q, frame="base")["smr"]
        cells.append(true - cell.robot.nominal_target_positions(Q)["smr"])
    ms_cells = np.mean(np.sum(np.array(cells) ** 2, axis=2))
    ms_prior = np.mean(np.sum(prior["smr"] ** 2, axis=2))
    assert 1e-7 < ms_prior < 1e-5  # about a millimetre: the uncalibrated arm
    assert 0.6 < ms_cells / ms_prior < 1.6, (ms_cells, ms_prior)


def test_a_perfect_robot_has_no_prior_error() -> None:
    prior = nominal_point_errors(CellConfig.ideal(), Q, draws=4)
    assert max(np.max(np.abs(v)) for v in prior.values()) < 1e-12
