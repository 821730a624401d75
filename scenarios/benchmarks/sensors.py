"""Virtual sensors (issue 4 benchmark): 1-sigma errors at the cube centre, and time per call.

Errors are evaluated at the centre of the paper's cube (base frame (1000, 100, 900) mm, robot
base at the world origin), along and across the line of sight (sensor to point; for the rig the
mean direction from the point to its four cameras), from the covariances the sensors return:

* tracker (default station): one reading and the mean of 20;
* camera rig (default pose, all four cameras): one shot and the mean of 20 (random part), the
  systematic calibration part (default :class:`sim.camera.RigCalibrationErrorModel`, the same for
  every repeat), and their sum;
* both fused in the world frame (:func:`calib.fusion.fuse`, known station poses).

Timing: ``LaserTracker.measure`` and ``CameraRig.measure`` on 80 cube-grid poses with 20
repeats (ray casts included), ``repeats`` runs after one warm-up; median, min, max in ms.

Run ``python -m scenarios.benchmarks.sensors [--quick]``.
"""

from __future__ import annotations

import argparse
import time
from typing import Any

import numpy as np

from calib import transforms as tf
from calib.camera import triangulate
from calib.fusion import fuse, to_frame
from calib.ik import solve
from calib.uncertainty import covariance_along_across
from calib.units import MS_PER_S, UM_PER_M
from models.kr5_arc import FIXTURE_TARGETS, SMR_OFFSET
from sim.camera import CameraRig
from sim.robot import SimRobot
from sim.tracker import LaserTracker

__all__ = ["CUBE_CENTRE_BASE_M", "run"]

#: Centre of the paper's 80-point cube in the robot base frame, m.
CUBE_CENTRE_BASE_M = np.array([1.0, 0.1, 0.9])


def _um(cov: np.ndarray, los: np.ndarray) -> tuple[float, float]:
    a, c = covariance_along_across(cov, los)
    return float(a) * UM_PER_M, float(c) * UM_PER_M


def _facing(p: np.ndarray, target: np.ndarray, axis: int) -> np.ndarray:
    d = target - p
    d /= np.linalg.norm(d)
    x = np.cross([0.0, 0.0, 1.0], d)
    x /= np.linalg.norm(x)
    if axis == 2:
        return np.stack([x, np.cross(d, x), d], 1)
    return np.stack([x, d, np.cross(x, d)], 1)


def _cube(n_side: int) -> np.ndarray:
    g = np.linspace(-0.1, 0.1, n_side)
    pts = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    return pts + CUBE_CENTRE_BASE_M


def run(quick: bool = False) -> dict[str, Any]:
    """Compute the figures; ``quick`` times fewer runs on fewer poses."""
    trk = LaserTracker()
    rig = CameraRig()
    robot = SimRobot(scene_decorators=[trk.add_to_spec, rig.add_to_spec])
    p_w = tf.apply(robot.T_world_base, CUBE_CENTRE_BASE_M)
    out: dict[str, Any] = {}

    # tracker
    p_t = tf.apply(trk.T_tracker_world, p_w)
    c1 = trk.covariance_at(p_t)[0]
    out["tracker_range_m"] = float(np.linalg.norm(p_t))
    out["tracker_single_um"] = _um(c1, p_t)
    out["tracker_mean20_um"] = _um(c1 / 20, p_t)

    # rig: all four cameras, analytic covariances at the point
    p_r = tf.apply(rig.T_rig_world, p_w)
    sig = rig.config.centroid_sigma_px
    pix = np.stack([c.project(p_r, distort=False) for c in rig.calibrated_cameras])
    tri = triangulate(pix, rig.calibrated_cameras, sigma_px=sig)
    los_r = np.mean([c.center for c in rig.calibrated_cameras], axis=0) - p_r
    c_sys = rig.systematic_covariance(
        p_r[None], tri.sensitivity[None], np.ones((1, len(rig.cameras)), bool)
    )[0]
    out["rig_mean_distance_m"] = float(
        np.mean([np.linalg.norm(c.center - p_r) for c in rig.cameras])
    )
    out["rig_single_um"] = _um(tri.cov, los_r)
    out["rig_mean20_random_um"] = _um(tri.cov / 20, los_r)
    out["rig_systematic_um"] = _um(c_sys, los_r)
    out["rig_mean20_total_um"] = _um(tri.cov / 20 + c_sys, los_r)

    # fusion in the world frame (tracker mean of 20 + rig total)
    ct_w = to_frame(p_t[None], (c1 / 20)[None], trk.T_world_tracker)[1]
    cr_w = to_frame(p_r[None], (tri.cov / 20 + c_sys)[None], rig.T_world_rig)[1]
    f = fuse([p_w[None], p_w[None]], [ct_w, cr_w])
    out["fused_um_along_tracker_beam"] = _um(f.cov[0], trk.head_position - p_w)

    # timings on cube poses
    pts = _cube(3 if quick else 5)  # 27 or 125 poses; the first 80 are used when available
    pts = pts[:80]
    r_t = np.stack([_facing(p, trk.head_position, 2) for p in pts])
    q_t = solve(robot.nominal, pts, SMR_OFFSET, orientations=r_t).q
    photo1 = next(t for t in FIXTURE_TARGETS if t.name == "photo_1")
    aim = rig.camera_centers_world().mean(axis=0)
    r_c = np.stack([_facing(p, aim, 1) for p in pts])
    q_c = solve(robot.nominal, pts, photo1.offset, orientations=r_c).q
    runs = 3 if quick else 7
    rng = np.random.default_rng(0)
    times: dict[str, list[float]] = {"tracker": [], "rig": []}
    for k in range(runs + 1):
        t0 = time.perf_counter()
        mt = trk.measure(robot, q_t, rng)
        t1 = time.perf_counter()
        mc = rig.measure(robot, q_c, rng, targets=("photo_1",))["photo_1"]
        t2 = time.perf_counter()
        if k:
            times["tracker"].append((t1 - t0) * MS_PER_S)
            times["rig"].append((t2 - t1) * MS_PER_S)
    out["n_poses"] = len(pts)
    out["tracker_valid"] = mt.n_valid
    out["rig_valid"] = mc.n_valid
    for key, v in times.items():
        out[f"{key}_measure_ms"] = {
            "median": float(np.median(v)),
            "min": float(np.min(v)),
            "max": float(np.max(v)),
        }
    return out


def main() -> None:
    """Print the figures as a table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer poses and runs")
    res = run(quick=ap.parse_args().quick)
    print("1-sigma at the cube centre (along / across the line of sight), um")
    rows = [
        ("tracker, one reading", "tracker_single_um"),
        ("tracker, mean of 20", "tracker_mean20_um"),
        ("rig, one shot (random)", "rig_single_um"),
        ("rig, mean of 20 (random)", "rig_mean20_random_um"),
        ("rig, systematic (calibration)", "rig_systematic_um"),
        ("rig, mean of 20 total", "rig_mean20_total_um"),
        ("fused (along tracker beam)", "fused_um_along_tracker_beam"),
    ]
    for label, key in rows:
        a, c = res[key]
        print(f"  {label:32s} {a:8.1f} / {c:8.1f}")
    print(
        f"tracker range {res['tracker_range_m']:.3f} m; rig mean camera distance "
        f"{res['rig_mean_distance_m']:.3f} m"
    )
    for key in ("tracker", "rig"):
        t = res[f"{key}_measure_ms"]
        print(
            f"{key}.measure, {res['n_poses']} poses x 20 repeats: median {t['median']:.1f} ms "
            f"(min {t['min']:.1f}, max {t['max']:.1f}); valid {res[f'{key}_valid']}"
        )


if __name__ == "__main__":
    main()
