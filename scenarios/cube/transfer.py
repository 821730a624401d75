"""The station transfer (the paper's section 4.3 and Table 4).

The robot holds the SMR still at five common points; the tracker measures them from station 1,
is moved to station 2 (turned about the robot's vertical axis) and measures them again; every
method maps station 1 onto station 2. A seeded Monte Carlo over fresh tracker noise (the same
robot and stations) says which method is best and by how much. The same methods run on the
paper's own five points.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from calib import transforms as tf
from calib.registration import METHODS, Registration, register, register_batch
from calib.units import ARCSEC_PER_RAD, MM, MM2_PER_M2, MM_PER_M
from scenarios.cube.config import PAPER_METHOD_KEY, CubeConfig
from scenarios.pipeline.cube_plan import UnreachableCubeError
from scenarios.pipeline.ml_covariances import transfer_covariances
from scenarios.pipeline.paper_cube import CUBE_CORNER_MM, CUBE_EDGE_MM
from scenarios.pipeline.registration import rotation_error_rad
from sim.cell import Cell
from sim.measurement import Measurement

__all__ = ["TransferRun", "best_of", "paper_transfer", "second_station", "station_transfer"]

Array = NDArray[np.float64]


@dataclass
class TransferRun:
    """The station-transfer experiment (SI units)."""

    points_base: Array  # (K, 3)
    q: Array  # (K, 6)
    station1: Any  # Measurement from station 1
    station2: Any  # Measurement from station 2
    T_true: Array  # T_station2_station1
    registrations: dict[str, Registration]
    stats: dict[str, dict[str, Any]]
    monte_carlo: dict[str, dict[str, float]]
    times_s: dict[str, float]
    tracker2: Any


def _transfer_stats(reg: Registration, T_true: Array, truth1: Array) -> dict[str, Any]:
    tre = np.linalg.norm(reg.apply(truth1) - tf.apply(T_true, truth1), axis=1)
    rot = rotation_error_rad(reg.rotation, T_true[:3, :3])
    return {
        "per_point_mm": (reg.point_errors * MM_PER_M).tolist(),
        "rms_mm": float(reg.rms * MM_PER_M),
        "true_tre_per_point_mm": (tre * MM_PER_M).tolist(),
        "true_tre_rms_mm": float(np.sqrt(np.mean(tre**2)) * MM_PER_M),
        "true_rotation_error_arcsec": rot * ARCSEC_PER_RAD,
    }


def best_of(values: dict[str, float]) -> dict[str, Any]:
    """Rank methods by value, smallest first.

    Values equal to 8 significant digits tie (then the name decides), so last-bit differences
    between least-squares methods do not decide the ranking.
    """

    def key(m: str) -> tuple[float, str]:
        return (float(f"{values[m]:.8g}"), m)

    order = sorted(values, key=key)
    ties = [m for m in order if key(m)[0] == key(order[0])[0]]
    best, second, worst = order[0], order[1], order[-1]
    return {
        "method": best,
        "value_mm": values[best],
        "runner_up": second,
        "runner_up_value_mm": values[second],
        "worst": worst,
        "worst_value_mm": values[worst],
        "margin_vs_runner_up_percent": 100.0 * (values[second] - values[best]) / values[second],
        "margin_vs_worst_percent": 100.0 * (values[worst] - values[best]) / values[worst],
        "ranking": order,
        "tied_with_best": ties[1:],
    }


def second_station(cell: Cell, yaw_deg: float, *, pivot_base: ArrayLike | None = None) -> Any:
    """The tracker moved to a second station for the transfer experiment.

    Station 1's pose turned by ``yaw_deg`` about the vertical axis through ``pivot_base`` (base
    frame, m; default the paper's cube centre), so the head keeps its distance to the working
    volume and a robot-held SMR can face both stations within its acceptance cone (about
    +-30 deg). (``sim.tracker.second_station_pose`` is 60 deg away as seen from the cube: too
    far for one SMR orientation.)
    """
    from sim.tracker import LaserTracker

    if pivot_base is None:
        pivot_base = np.asarray(CUBE_CORNER_MM) * MM + 0.5 * CUBE_EDGE_MM * MM
    pivot = tf.apply(cell.T_world_base, np.asarray(pivot_base, dtype=np.float64))
    turn = tf.homogeneous(tf.rot_z(np.radians(yaw_deg)))
    t_pivot = tf.translation(pivot)
    pose = t_pivot @ turn @ tf.inverse(t_pivot) @ cell.tracker.T_world_tracker
    # The same instrument moved: its systematic errors (encoders, ADM, beam offsets) are drawn
    # from the same stream as station 1's, so they are the same parameters.
    from sim.cell import stream_generator

    same_instrument = stream_generator(cell.seed, "tracker_systematic")
    return LaserTracker(cell.tracker.config, pose, name="tracker_station_2", rng=same_instrument)


def _batch_stats(
    method: str,
    source: Array,
    target: Array,
    ml_covs: dict[str, Any],
    truth1: Array,
    T_true: Array,
) -> dict[str, Any]:
    """The Monte Carlo of one method: every trial's readings registered at once (mm figures).

    Args:
        method: the registration method.
        source: ``(trials, K, 3)`` station-1 points, m.
        target: ``(trials, K, 3)`` station-2 points, m.
        ml_covs: the covariances ``ml`` is given (per point, m^2; optional common mode).
        truth1: ``(K, 3)`` the points' true station-1 positions, m.
        T_true: the true ``T_station2_station1``.
    """
    trials, k = source.shape[:2]
    if method == "ml":
        batch = register_batch(
            source,
            target,
            method,
            source_cov=np.broadcast_to(ml_covs["source_cov"], (trials, k, 3, 3)),
            target_cov=np.broadcast_to(ml_covs["target_cov"], (trials, k, 3, 3)),
            target_common_cov=ml_covs.get("target_common_cov"),
        )
    else:
        batch = register_batch(source, target, method)
    mapped = np.einsum("bij,kj->bki", batch.rotations, truth1) + batch.translations[:, None]
    tre = np.linalg.norm(mapped - tf.apply(T_true, truth1)[None], axis=2)
    tre_rms = np.sqrt(np.mean(tre**2, axis=1))
    return {
        "trials": int(trials),
        "residual_rms_mean_mm": float(np.mean(batch.rms) * MM_PER_M),
        "true_tre_rms_mean_mm": float(np.mean(tre_rms) * MM_PER_M),
        "true_tre_rms_sem_mm": float(np.std(tre_rms, ddof=1) / np.sqrt(trials) * MM_PER_M)
        if trials > 1
        else 0.0,
    }


def _first_readings(m: Measurement, points: Array, cov: Array, repeats: int) -> Measurement:
    """The reported trial of a station: ``m`` with its first ``repeats`` readings' mean."""
    return Measurement(
        points=points,
        cov=cov,
        valid=m.valid,
        reasons=m.reasons,
        frame=m.frame,
        sensor=m.sensor,
        n_repeats=repeats,
        target=m.target,
    )


def station_transfer(
    cell: Cell,
    config: CubeConfig,
    points_base: Array,
    q: Array,
    tracker2: Any,
    clock: Callable[[], float],
) -> TransferRun:
    """Measure the common points from both stations and register station 1 onto station 2."""
    rng1 = cell.rngs["tracker"]
    rng2 = cell.rngs["tracker_station_2"]
    r = config.repeats
    trials = config.monte_carlo
    # one call per station gives the reported trial (first r readings) and the Monte Carlo
    # (trials x r readings: fresh noise, the same robot and stations)
    cell.visit(q)  # the robot holds the SMR at each point while both stations measure it
    m1 = cell.measure_tracker(q, repeats=r * trials, rng=rng1, return_raw=True)
    m2 = cell.measure_tracker(q, repeats=r * trials, rng=rng2, tracker=tracker2, return_raw=True)
    for m, label in ((m1, "station 1"), (m2, "station 2")):
        if not np.all(m.valid):
            raise UnreachableCubeError(
                f"station transfer: the tracker at {label} cannot measure every common point "
                f"({m.summary()}); change station2_yaw_deg or transfer_points_mm"
            )
    k = len(points_base)
    raw1 = m1.raw.reshape(k, trials, r, 3).mean(axis=2)  # (K, trials, 3)
    raw2 = m2.raw.reshape(k, trials, r, 3).mean(axis=2)
    st1, st2 = raw1[:, 0], raw2[:, 0]
    truth_w = cell.robot.target_positions(q, frame="world")["smr"]
    truth1 = tf.apply(cell.tracker.T_tracker_world, truth_w)
    T_true = tracker2.T_tracker_world @ cell.tracker.T_world_tracker
    cov1 = cell.tracker.covariance_at(st1, r)
    cov2 = tracker2.covariance_at(st2, r)
    regs, stats, times, mc = {}, {}, {}, {}
    source, target = np.swapaxes(raw1, 0, 1), np.swapaxes(raw2, 0, 1)  # (trials, K, 3)
    ml_covs = {"source_cov": cov1, "target_cov": cov2}
    if cell.config.ml_covariances:
        # The instrument's systematic part as the common mode it is (same theta at both).
        ml_covs = transfer_covariances(cell.tracker, tracker2, st1, st2, r) or ml_covs
    for method in METHODS:
        covs = ml_covs if method == "ml" else {}
        regs[method] = register(st1, st2, method, **covs)
        stats[method] = _transfer_stats(regs[method], T_true, truth1)
        t_calls = []
        for _ in range(config.timing_calls):
            t0 = clock()
            register(st1, st2, method, **covs)
            t_calls.append(clock() - t0)
        times[method] = float(np.median(t_calls))
        mc[method] = _batch_stats(method, source, target, ml_covs, truth1, T_true)
    return TransferRun(
        points_base=points_base,
        q=q,
        station1=_first_readings(m1, st1, cov1, r),
        station2=_first_readings(m2, st2, cov2, r),
        T_true=T_true,
        registrations=regs,
        stats=stats,
        monte_carlo=mc,
        times_s=times,
        tracker2=tracker2,
    )


def paper_transfer(paper: dict[str, Any]) -> dict[str, Any]:
    """Every method on the paper's own five points (Table 4), beside the paper's figures."""
    t4 = paper["table4_station_transfer"]
    s1 = np.asarray(t4["station1"], dtype=np.float64) * MM
    s2 = np.asarray(t4["station2"], dtype=np.float64) * MM
    methods = {}
    for method in METHODS:
        reg = register(s1, s2, method)
        key = PAPER_METHOD_KEY.get(method)
        methods[method] = {
            "per_point_mm": (reg.point_errors * MM_PER_M).tolist(),
            "rms_mm": float(reg.rms * MM_PER_M),
            "sse_mm2": float(reg.sse * MM2_PER_M2),
            "paper_per_point_mm": None if key is None else t4["per_point_error"][key],
            "paper_rms_mm": None if key is None else t4["rms_row"][key],
            "paper_execution_time_s": None if key is None else t4["execution_time_s"][key],
        }
    rms = {m: v["rms_mm"] for m, v in methods.items()}
    return {"methods": methods, "best_by_residual_rms": best_of(rms)}
