"""The default camera layout and tool orientation: what each sensor sees, and the cube ratio.

Issue 13, item 4: every camera target the cube registration uses is seen by three or more
cameras on most cube poses, the tracker sees the SMR on every pose, and the camera/tracker cube
residual ratio (SVD registration against the robot's nominal points) lies in the paper's band
(Table 2: 0.39 against 0.074 mm, ratio 5; its text "about 10 times"; the issue: 3 to 15).
"""

import numpy as np
import pytest

from calib import transforms as tf
from scenarios.pipeline.cube_plan import (
    PHOTO_NORMALS,
    facing_rotation,
    plan_paper_cube,
    roll_towards,
    sensor_position_world,
)
from scenarios.pipeline.measure import PHOTO_TARGETS, measure_and_register
from sim.cell import CellConfig, build_cell
from sim.rig_layouts import LEGACY_LAYOUT, RIG_LAYOUTS

SEEDS = range(10)


@pytest.fixture(scope="module")
def cubes():
    out = []
    for seed in SEEDS:
        cell = build_cell(CellConfig(), seed)
        out.append((cell, plan_paper_cube(cell)))
    return out


def test_default_target_seen_by_three_cameras_and_smr_by_tracker(cubes):
    """The target the cube registration uses is seen by 3+ cameras; the others face away.

    The fixture is the paper's "multi-faced fixture": four targets on the four side faces, 90
    deg apart, so that some face is in view wherever the arm goes. On the cube the tool turns
    ``photo_2`` to the rig; the other three face 90 to 180 deg away from it, beyond the
    targets' 70 deg incidence limit for every camera (no camera can see them, and none is
    blocked by the arm instead). ``tests/sim/test_camera_errors.py`` shows all four targets
    seen by 3+ cameras on most poses with the twelve-camera ``surround`` layout.
    """
    for cell, cube in cubes:
        share, why = {}, {}
        for t in PHOTO_TARGETS:
            seen, reason, _ = cell.camera_rig.visibility(cell.robot, cube.q_cmd, t)
            share[t] = float(np.mean(seen.sum(1) >= 3))
            why[t] = {str(r).split(" ")[0] for r in reason[~seen]}
        best = max(share, key=share.get)
        assert best == "photo_2" and share[best] >= 0.9, (cell.seed, share)
        assert all(why[t] == {"incidence"} for t in PHOTO_TARGETS if t != best), why
        seen, why, _ = cell.tracker.visibility(cell.robot, cube.q_cmd)
        assert seen.all(), (cell.seed, sorted(set(why[~seen])))
        # the SMR looks down the beam
        p, n = cell.robot.target_positions_and_normals(cube.q_cmd, frame="world")
        to_trk = cell.tracker.head_position - p["smr"]
        to_trk /= np.linalg.norm(to_trk, axis=1, keepdims=True)
        assert np.degrees(np.arccos(np.min(np.sum(to_trk * n["smr"], 1)))) < 10.0


def test_roll_turns_a_target_to_the_direction_and_keeps_the_axis():
    r0 = facing_rotation([1.0, 0.1, 0.05])
    d = np.array([0.2, -0.9, 0.4])
    r, name = roll_towards(r0, d)
    assert r[:, 2] == pytest.approx(r0[:, 2])
    n = r @ PHOTO_NORMALS[name]
    in_plane = d - (d @ r[:, 2]) * r[:, 2]
    assert n == pytest.approx(in_plane / np.linalg.norm(in_plane))
    with pytest.raises(ValueError, match="along the flange z axis"):
        roll_towards(r0, r0[:, 2])


def test_legacy_cell_keeps_the_first_layout_and_tool_orientation():
    config = CellConfig.legacy()
    assert config.rig_layout == LEGACY_LAYOUT
    cell = build_cell(config, 0)
    az, _, facing, _ = RIG_LAYOUTS[LEGACY_LAYOUT]
    assert cell.camera_rig.config.azimuths_deg == az and facing == "sensors"
    cube = plan_paper_cube(cell)
    centre = tf.inverse(cell.T_world_base)
    dirs = [
        tf.apply(centre, sensor_position_world(s)) - cube.points_base.mean(0)
        for s in (cell.tracker, cell.camera_rig)
    ]
    mean = np.mean([d / np.linalg.norm(d) for d in dirs], axis=0)
    assert cube.orientation == pytest.approx(facing_rotation(mean))
    # the defect it keeps: cameras 2 and 3 never see photo_2
    mask = cell.camera_rig.visibility(cell.robot, cube.q_cmd, "photo_2")[0]
    assert not mask[:, 2:].any()


def test_cube_residual_ratio_in_the_papers_band(cubes):
    """Camera over tracker cube residual (SVD, against the nominal points), one repeat each.

    Both residuals carry the robot's own error over the cube (the link errors, 0.09 to 0.29 mm
    on these seeds), so a seed whose robot errs twice as much as the others pulls the ratio
    down: seed 6 (tracker residual 0.29 mm, ratio 2.3). The test asks the band of 9 of the 10
    seeds, and that a seed outside it is such a robot.
    """
    ratios, trk = [], []
    for cell, cube in cubes:
        runs = measure_and_register(cell, cube.q_cmd, repeats=1)
        assert runs["tracker"].measurement.n_valid == 80
        assert runs["camera_rig"].measurement.n_valid == 80
        trk.append(runs["tracker"].stats["svd"]["rms_mm"])
        ratios.append(runs["camera_rig"].stats["svd"]["rms_mm"] / trk[-1])
    ratios, trk = np.array(ratios), np.array(trk)
    inside = (ratios > 3.0) & (ratios < 15.0)
    assert inside.sum() >= 9 and 5.0 <= np.median(ratios) <= 10.0, np.round(ratios, 2)
    assert np.all(trk[~inside] > 1.5 * np.median(trk)), (np.round(ratios, 2), np.round(trk, 3))
