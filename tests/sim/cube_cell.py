"""The paper's 80-point cube measured in a small virtual cell (sim and calib only).

Built as the cube scenario builds it (robot with drawn errors and gravity, tracker and rig at
their default stations, one flange orientation facing the sensors, IK on the nominal model from
the home pose), without importing the scenarios, so sensor tests do not depend on them.
"""

from dataclasses import dataclass

import numpy as np

from calib.ik import solve
from calib.registration import register
from models.kr5_arc import FIXTURE_TARGETS, HOME_Q
from sim.camera import CameraRig, CameraRigConfig
from sim.robot import Perturbation, PerturbationConfig, SimRobot
from sim.tracker import LaserTracker, TrackerConfig

#: The paper's cube: corner (895, 30, 875) mm in the base frame, 200 mm edge, 4 x 4 x 5 levels.
CORNER_M = np.array([0.895, 0.030, 0.875])
EDGE_M = 0.2
GRID = (4, 4, 5)
OFFSETS = {t.name: np.asarray(t.offset, dtype=np.float64) for t in FIXTURE_TARGETS}


def cube_points() -> np.ndarray:
    axes = [CORNER_M[k] + np.linspace(0.0, EDGE_M, GRID[k]) for k in range(3)]
    z, y, x = np.meshgrid(axes[2], axes[1], axes[0], indexing="ij")
    return np.stack([x.ravel(), y.ravel(), z.ravel()], axis=1)


def _facing(direction: np.ndarray) -> np.ndarray:
    z = direction / np.linalg.norm(direction)
    x = np.cross([0.0, 0.0, 1.0], z)
    x /= np.linalg.norm(x)
    return np.stack([x, np.cross(z, x), z], axis=1)


@dataclass
class CubeCell:
    robot: SimRobot
    tracker: LaserTracker
    rig: CameraRig
    q: np.ndarray


def build(seed: int, tracker_config: TrackerConfig, rig_config: CameraRigConfig) -> CubeCell:
    """Robot errors, the tracker's and the rig's systematic draws all from ``seed``."""
    ss = np.random.SeedSequence(seed).spawn(3)
    pert = Perturbation.draw(PerturbationConfig(), np.random.default_rng(ss[0]))
    trk = LaserTracker(tracker_config, rng=np.random.default_rng(ss[1]))
    rig = CameraRig(rig_config, rng=np.random.default_rng(ss[2]))
    robot = SimRobot(pert, gravity=True)
    cube = cube_points()
    centre = cube.mean(axis=0)
    dirs = [p - centre for p in (trk.head_position, rig.camera_centers_world().mean(axis=0))]
    orient = _facing(np.mean([d / np.linalg.norm(d) for d in dirs], axis=0))
    q = solve(robot.nominal, cube, OFFSETS["smr"], orientations=orient, seed=HOME_Q).q
    return CubeCell(robot, trk, rig, q)


def residual_rms(nominal: np.ndarray, measurement) -> float:
    """RMS of ``measured - T nominal`` after an SVD registration of the measured points, m."""
    p, _, idx = measurement.valid_points()
    reg = register(nominal[idx], p, method="svd")
    return float(np.sqrt(np.mean(np.sum((p - reg.apply(nominal[idx])) ** 2, axis=1))))


def best_camera_target(measurements: dict) -> str:
    """The photogrammetry target seen at the most points, then by the most cameras."""
    return min(
        measurements,
        key=lambda t: (-measurements[t].n_valid, -int(measurements[t].n_sources.sum()), t),
    )


__all__ = ["CubeCell", "best_camera_target", "build", "cube_points", "residual_rms"]
