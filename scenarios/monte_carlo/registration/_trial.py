"""Monte Carlo study ``registration``: one trial's computation (:func:`trial`).

One trial (lean: the cube scenario's own functions, without its report, files or recording):

1. **Cell.** :func:`sim.cell.build_cell` with a seed drawn from the trial's seed sequence:
   a new robot perturbation (link errors, joint offsets, fixture), gravity deflection, new
   tracker and camera noise and a new systematic rig-calibration error. The **stations** move
   too: the tracker is shifted uniformly within ``+-station_shift_mm`` along world x and y
   (a quarter of it along z) and turned about its own vertical axis by up to
   ``+-station_yaw_deg``; the camera rig is turned about the vertical through the cube centre by
   up to ``+-rig_yaw_deg`` and shifted within ``+-rig_shift_mm``. (The draws use the trial's
   own stream ``SeedSequence(seed, spawn_key=(k, 1))``; the cell's seed is the first 64 bits of
   ``SeedSequence(seed, spawn_key=(k, 0))``.)
2. **Cube.** The cube scenario's 80 points (:func:`scenarios.cube_registration.cube_points`) at
   the fixed tool orientation computed for the *default* stations (the robot program is written
   once, as in a real cell; the sensors are then set up around it), commanded with IK on the
   nominal model (:func:`scenarios.cube_registration.plan_cube`; the same in every trial, so it
   is solved once per worker process and reused).
3. **Measure and register**: both sensors measure the cube (``repeats`` per point) and every
   method of :data:`calib.registration.METHODS` registers the robot's nominal positions to the
   measurements (:func:`scenarios.pipeline.measure.measure_and_register`),
   together with the same method on noise-free measurements of the same robot (the reference
   that isolates what the sensor contributes).

Metrics per sensor and method (rows labelled ``sensor``, ``method``):

* ``residual_rms_mm``: what the user sees;
* ``rotation_error_arcsec``, ``translation_error_mm``: the **true** registration error against
  the simulator (angle of ``R_est R_true^T``; ``|t_est - t_true|`` of ``T_sensor_base``);
* ``tre_cube_rms_mm``: true target registration error RMS over the 80 cube points;
* ``tre_volume_rms_mm``, ``tre_volume_max_mm``: true TRE over the **working volume**, a
  5 x 5 x 5 grid spanning the bounding box of the paper's regions O..O5 (balls of 200 mm),
  ``TRE(p) = |T_est p - T_true p|`` for base-frame points ``p``;
* ``sensor_tre_volume_rms_mm``: the part of it the sensor causes (the estimate against the same
  method on noise-free measurements);
* for ``ml`` also ``nees_truth`` and ``nees_sensor``: ``e^T C^-1 e`` of the 6-vector error
  ``e = (omega, delta_t)`` (``R = exp([omega]x) R_hat``, ``t = t_hat + delta_t``, the
  convention of :mod:`calib.registration.result`) against the truth and against the noise-free
  reference, with ``C`` the covariance ``ml`` predicts; and ``predicted_tre_volume_rms_mm``,
  ``sqrt(mean_p trace(C_TRE(p)))`` over the grid from :meth:`Registration.tre_covariance`.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping
from typing import Any

import numpy as np

from calib import transforms as tf
from calib.registration import METHODS
from calib.units import MM, MM_PER_M, to_rad
from scenarios.monte_carlo import runner
from scenarios.monte_carlo.stats import nees

__all__ = ["SENSORS", "trial", "working_volume_grid"]

#: The sensors every trial registers.
SENSORS: tuple[str, ...] = ("tracker", "camera_rig")


# ----------------------------------------------------------------------------- geometry
def working_volume_grid(levels: int = 5) -> np.ndarray:
    """``(levels^3, 3)`` base-frame points (m) filling the bounding box of the regions O..O5."""
    from scenarios.pipeline.regions import REGIONS

    centres = np.array([r.centre_m for r in REGIONS.values()])
    radius = max(r.radius_m for r in REGIONS.values())
    lo, hi = centres.min(axis=0) - radius, centres.max(axis=0) + radius
    axes = [np.linspace(lo[i], hi[i], levels) for i in range(3)]
    g = np.meshgrid(*axes, indexing="ij")
    return np.stack([a.ravel() for a in g], axis=1)


@functools.lru_cache(maxsize=4)
def _cube_program(noise: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, str]:
    """The cube, its tool orientation and nominal-IK commands, and the camera target.

    All for the default stations and the nominal model, so the same in every trial: solved once
    per process. The camera target is the one the cube scenario's ``auto`` choice
    (:func:`scenarios.pipeline.measure.choose_camera_target`) picks in the default cell; the
    trials then measure only that one (a quarter of the imaging work).
    """
    from scenarios.pipeline.cube_plan import plan_paper_cube
    from scenarios.pipeline.measure import PHOTO_TARGETS, choose_camera_target
    from sim.cell import CellConfig, build_cell

    cell = build_cell(CellConfig(tracker_noise=noise, camera_noise=noise), 0)
    cube = plan_paper_cube(cell)
    pts, orientation, q = cube.points_base, cube.orientation, cube.q_cmd
    target = choose_camera_target(cell.measure_camera(q, repeats=1, targets=PHOTO_TARGETS))
    for a in (pts, orientation, q):
        a.setflags(write=False)
    return pts, orientation, q, target


def _station_poses(
    opts: Mapping[str, Any], rng: np.random.Generator, cube_centre_base: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Tracker and rig poses moved within the study's ranges (module docstring)."""
    from sim.rig_layouts import default_rig_pose
    from sim.tracker import default_tracker_pose

    s = opts["station_shift_mm"] * MM
    shift = rng.uniform(-1.0, 1.0, 3) * np.array([s, s, 0.25 * s])
    yaw = to_rad(opts["station_yaw_deg"]) * rng.uniform(-1.0, 1.0)
    t_trk = default_tracker_pose()
    t_trk = tf.translation(shift) @ t_trk @ tf.homogeneous(tf.rot_z(yaw))
    rs = opts["rig_shift_mm"] * MM
    rig_shift = rng.uniform(-1.0, 1.0, 3) * rs
    rig_yaw = to_rad(opts["rig_yaw_deg"]) * rng.uniform(-1.0, 1.0)
    pivot = tf.translation(cube_centre_base)  # base = world in the default cell
    turn = pivot @ tf.homogeneous(tf.rot_z(rig_yaw)) @ tf.inverse(pivot)
    t_rig = tf.translation(rig_shift) @ turn @ default_rig_pose()
    return t_trk, t_rig


def _error_vector(r_hat: np.ndarray, t_hat: np.ndarray, r: np.ndarray, t: np.ndarray) -> np.ndarray:
    """``(omega, delta_t)`` with ``R = exp([omega]x) R_hat`` and ``t = t_hat + delta_t``."""
    return np.concatenate([tf.matrix_to_rotvec(r @ r_hat.T), t - t_hat])


# ----------------------------------------------------------------------------- the trial
def trial(opts: Mapping[str, Any], k: int, ss: np.random.SeedSequence) -> dict[str, Any]:
    """Trial ``k`` (module docstring); returns ``{"rows": [...], "ml": {...}, "cell": {...}}``.

    A cell whose measurements cannot be registered (a ``ValueError`` of the cube scenario's
    measurement and analysis, e.g. fewer than 3 points seen) gives no rows and ``"failed"``:
    the reason; the study counts it instead of stopping.
    """
    from scenarios.pipeline.measure import measure_and_register
    from sim.cell import CellConfig, build_cell

    del k
    cell_seed = runner.cell_seed(ss)
    rng = np.random.default_rng(np.random.SeedSequence(ss.entropy, spawn_key=(*ss.spawn_key, 1)))
    pts, _orientation, q_cmd, camera_target = _cube_program(opts["noise"])
    t_trk, t_rig = _station_poses(opts, rng, pts.mean(axis=0))
    base = CellConfig() if opts["error_floor"] else CellConfig.legacy()
    cfg = base.with_(
        tracker_noise=opts["noise"],
        camera_noise=opts["noise"],
        tracker_pose=tuple(map(tuple, t_trk)),
        rig_pose=tuple(map(tuple, t_rig)),
    )
    cell_info = {
        "seed": cell_seed,
        "tracker_station_world_m": t_trk[:3, 3].tolist(),
        "rig_origin_world_m": t_rig[:3, 3].tolist(),
        "camera_target": camera_target,
    }
    try:
        cell = build_cell(cfg, cell_seed)  # a rig that sees nothing of the volume raises here
        sensors = measure_and_register(
            cell, np.asarray(q_cmd), repeats=opts["repeats"], camera_target=camera_target
        )
    except ValueError as exc:  # a cell the sensors cannot register (too few points seen ...)
        return {"rows": [], "failed": f"{type(exc).__name__}: {exc}", "cell": cell_info}
    grid = working_volume_grid(opts["grid"])
    rows: list[dict[str, Any]] = []
    ml_extra: dict[str, Any] = {}
    for name in SENSORS:
        run = sensors[name]
        t_true = run.T_true
        truth_grid = tf.apply(t_true, grid)
        for method in METHODS:
            reg = run.registrations[method]
            ref = run.references[method]
            st = run.stats[method]
            tre = np.linalg.norm(reg.apply(grid) - truth_grid, axis=1)
            sens = np.linalg.norm(reg.apply(grid) - ref.apply(grid), axis=1)
            m = {
                "n_points": float(st["n_points"]),
                "residual_rms_mm": st["rms_mm"],
                "rotation_error_arcsec": st["true_rotation_error_arcsec"],
                "translation_error_mm": st["true_translation_error_mm"],
                "tre_cube_rms_mm": st["true_tre_rms_mm"],
                "tre_volume_rms_mm": float(np.sqrt(np.mean(tre**2)) * MM_PER_M),
                "tre_volume_max_mm": float(np.max(tre) * MM_PER_M),
                "sensor_tre_volume_rms_mm": float(np.sqrt(np.mean(sens**2)) * MM_PER_M),
            }
            if method == "ml" and reg.covariance is not None:
                cov = np.asarray(reg.covariance)
                e_truth = _error_vector(
                    reg.rotation, reg.translation, t_true[:3, :3], t_true[:3, 3]
                )
                e_sens = _error_vector(reg.rotation, reg.translation, ref.rotation, ref.translation)
                m["nees_truth"] = float(nees(e_truth[None], cov[None])[0])
                m["nees_sensor"] = float(nees(e_sens[None], cov[None])[0])
                tre_cov = reg.tre_covariance(grid)
                m["predicted_tre_volume_rms_mm"] = float(
                    np.sqrt(np.mean(np.trace(tre_cov, axis1=1, axis2=2))) * MM_PER_M
                )
                ml_extra[name] = {
                    "error_truth": e_truth.tolist(),
                    "error_sensor": e_sens.tolist(),
                    "covariance": cov.tolist(),
                }
            rows.append({"labels": {"sensor": name, "method": method}, "metrics": m})
    return {"rows": rows, "ml": ml_extra, "cell": cell_info}
