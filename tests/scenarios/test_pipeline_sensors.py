"""The pipeline's calibration and evaluation steps measure with either sensor, in its frame."""

from __future__ import annotations

import numpy as np
import pytest

from calib import transforms as tf
from scenarios.pipeline.calibration import TARGET_OFFSETS, base_frame_dataset
from scenarios.pipeline.evaluation import evaluate, measure_points
from sim.cell import CellConfig, build_cell


@pytest.fixture(scope="module")
def cell_and_poses():
    from scenarios.monte_carlo.crossover._plan import cube_program

    cell = build_cell(CellConfig(tracker_noise="off", camera_noise="off"), 3)
    q = np.array(cube_program().q_cube[::4])  # 20 cube poses the rig sees with photo_2
    return cell, q


def test_rig_evaluation_is_in_the_rig_frame(cell_and_poses):
    cell, q = cell_and_poses
    targets = cell.robot.nominal_target_positions(q)["photo_2"]  # base frame, m
    T_bc = cell.T_base(cell.camera_rig)  # the true T_base_camera
    ev = evaluate(cell, q, targets, T_bc, 1, sensor="camera_rig", target="photo_2")
    seen = np.isfinite(ev.err_sensor)
    assert seen.sum() >= 15
    # exact rig (noise off) and the true transform: what the rig sees is the truth, and the
    # world error is the base-frame error of the photo target (not of the SMR)
    np.testing.assert_allclose(ev.err_sensor[seen], ev.err_true[seen], atol=1e-9)
    np.testing.assert_allclose(ev.err_noise_free, ev.err_true, atol=1e-9)
    truth = tf.apply(
        tf.inverse(cell.T_world_base), cell.robot.target_positions(q, frame="world")["photo_2"]
    )
    np.testing.assert_allclose(ev.err_true, np.linalg.norm(truth - targets, axis=1), atol=1e-12)
    # a registration 1 mm off along x: the world error is the truth seen through it
    shift = np.array([1e-3, 0.0, 0.0])
    shifted = tf.homogeneous(np.eye(3), shift) @ T_bc
    ev2 = evaluate(cell, q, targets, shifted, 1, sensor="camera_rig", target="photo_2")
    want = np.linalg.norm(ev2.truth_base + shift - targets, axis=1)  # its own visit's truth
    np.testing.assert_allclose(ev2.err_noise_free, want, atol=1e-12)


def test_tracker_is_the_default_and_the_rig_needs_its_target(cell_and_poses):
    cell, q = cell_and_poses
    m = measure_points(cell, q, repeats=1)
    assert m.frame == "tracker" and m.target == "smr"
    with pytest.raises(ValueError, match="target"):
        measure_points(cell, q, sensor="camera_rig")
    with pytest.raises(ValueError, match="sensor"):
        measure_points(cell, q, sensor="theodolite", target="smr")
    ds = base_frame_dataset(q, m.points, m.cov, np.eye(4))
    np.testing.assert_array_equal(ds.target_offset, TARGET_OFFSETS["smr"])
    ds2 = base_frame_dataset(q, m.points, m.cov, np.eye(4), target_offset=TARGET_OFFSETS["photo_2"])
    np.testing.assert_array_equal(ds2.target_offset, TARGET_OFFSETS["photo_2"])
