"""Calibration and test poses for the regional-accuracy scenario (Liu et al. 2016, section 4.2).

The regions and the random targets in them are in :mod:`scenarios.pipeline.regions`, the
D-optimal planner in :mod:`scenarios.pipeline.planner`; this module makes feasible poses of the
targets and offers the two public sets, :func:`calibration_poses` and
:func:`region_test_poses`.

**Feasibility.** Each target is solved by :func:`calib.ik.solve` on the controller's nominal
model (as a real controller would), inside the joint limits and in the arm configuration of the
seed (shoulder front, elbow up); then a visibility callable (the tracker's own ``measure``
through :func:`tracker_visibility`: line of sight, acceptance angle, range) must accept it.
Rejections are counted per reason.

Everything stochastic takes a :class:`numpy.random.Generator`; the same seed gives the same poses.
Units: metres and radians inside; mm in reports.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from calib import ik
from calib.kinematics import KinematicModel
from calib.units import to_rad
from models.kr5_arc import SMR_OFFSET
from scenarios.errors import ScenarioInputError, TooFewPointsError
from scenarios.pipeline.planner import PlanResult, plan_poses
from scenarios.pipeline.regions import (
    REGIONS,
    Region,
    draw_targets,
)

if TYPE_CHECKING:
    from sim.robot import SimRobot
    from sim.tracker import LaserTracker

__all__ = [
    "PoseSet",
    "VisibilityFn",
    "calibration_poses",
    "feasible_poses",
    "region_test_poses",
    "tracker_visibility",
]

Array = NDArray[np.float64]

#: A callable telling, for ``(N, 6)`` joint commands, which poses the sensor sees: returns
#: ``(valid (N,) bool, reasons (N,) str)``.
VisibilityFn = Callable[[Array], tuple[NDArray[np.bool_], NDArray[np.str_]]]


@dataclass(frozen=True)
class PoseSet:
    """Feasible poses: targets, commands and what was rejected on the way.

    Attributes:
        name: label (region name, ``"calibration"``).
        positions: ``(N, 3)`` commanded SMR positions, base frame, m.
        rotations: ``(N, 3, 3)`` commanded flange rotations, base frame.
        q: ``(N, 6)`` nominal-IK joint commands, rad.
        n_drawn: candidates drawn to get these.
        rejected: reason -> count (``"unreachable"``, ``"joint limits / configuration"``,
            ``"too close to a calibration point"``, and the visibility reasons).
    """

    name: str
    positions: Array
    rotations: Array
    q: Array
    n_drawn: int
    rejected: dict[str, int] = field(default_factory=dict)

    def __len__(self) -> int:
        return int(self.positions.shape[0])

    def subset(self, idx: ArrayLike, name: str | None = None) -> PoseSet:
        """The poses at ``idx`` (same rejection record)."""
        i = np.asarray(idx, dtype=np.intp)
        return PoseSet(
            name or self.name,
            self.positions[i],
            self.rotations[i],
            self.q[i],
            self.n_drawn,
            dict(self.rejected),
        )


def default_seed(positions: ArrayLike) -> Array:
    """IK seeds ``(N, 6)``: shoulder turned towards each target, elbow up, wrist bent.

    ``q1 = atan2(y, x)`` (D-H joint 1 points the arm's x_1 at the target), upper arm raised,
    forearm level, ``q5 = 40 deg`` away from the wrist singularity.
    """
    p = np.atleast_2d(np.asarray(positions, dtype=np.float64))
    q = np.zeros((p.shape[0], 6))
    q[:, 0] = np.arctan2(p[:, 1], p[:, 0])
    q[:, 1] = to_rad(-60.0)
    q[:, 2] = to_rad(-10.0)
    q[:, 4] = to_rad(40.0)
    return q


def feasible_poses(
    model: KinematicModel,
    positions: ArrayLike,
    rotations: ArrayLike,
    *,
    p_flange: ArrayLike = SMR_OFFSET,
    visible: VisibilityFn | None = None,
    seed: ArrayLike | None = None,
) -> tuple[Array, NDArray[np.bool_], NDArray[np.str_]]:
    """Solve nominal IK for targets and check limits, configuration and visibility.

    Args:
        model: the controller's (nominal) kinematic model, base frame.
        positions: ``(N, 3)`` SMR targets, m.
        rotations: ``(N, 3, 3)`` flange rotations.
        p_flange: the point on the flange placed on the target (m).
        visible: optional :data:`VisibilityFn` (e.g. :func:`tracker_visibility`).
        seed: ``(N, 6)`` IK seeds (default :func:`default_seed`).

    Returns:
        ``(q (N, 6) rad, ok (N,) bool, reasons (N,) str)``, reason ``""`` where ok.
    """
    pos = np.atleast_2d(np.asarray(positions, dtype=np.float64))
    rot = np.asarray(rotations, dtype=np.float64).reshape(-1, 3, 3)
    seeds = default_seed(pos) if seed is None else np.asarray(seed, dtype=np.float64)
    seeds = np.clip(seeds, model.joint_limits[:, 0], model.joint_limits[:, 1])
    res = ik.solve(
        model,
        pos,
        p_flange,
        orientations=rot,
        seed=seeds,
        raise_unreachable=False,
        on_flip="report",
        tol=1e-10,
    )
    q = np.atleast_2d(res.q)
    reasons = np.full(pos.shape[0], "", dtype=object)
    conv = np.atleast_1d(res.converged)
    cfg = np.atleast_1d(res.configuration_ok)
    lo, hi = model.joint_limits[:, 0], model.joint_limits[:, 1]
    inside = np.all((q >= lo - 1e-12) & (q <= hi + 1e-12), axis=1)
    # Keep a margin from the wrist singularity (q5 = 0) where joint 4 and 6 are confounded.
    wrist_ok = np.abs(np.sin(q[:, 4])) > np.sin(to_rad(5.0))
    reasons[~conv] = "unreachable"
    reasons[conv & ~(inside & cfg)] = "joint limits / configuration"
    reasons[conv & inside & cfg & ~wrist_ok] = "near wrist singularity"
    ok = conv & inside & cfg & wrist_ok
    if visible is not None and np.any(ok):
        idx = np.flatnonzero(ok)
        vis, why = visible(q[idx])
        vis = np.asarray(vis, dtype=bool)
        for k, v, w in zip(idx, vis, why, strict=True):
            if not v:
                ok[k] = False
                reasons[k] = str(w) or "not visible"
    return q, ok, reasons.astype(str)


def _normalise_reason(reason: str) -> str:
    """Group reasons with numbers in them ("smr faces away (52.1 deg > 30 deg)")."""
    return reason.split(" (")[0]


def _collect(
    name: str,
    model: KinematicModel,
    region: Region,
    n: int,
    rng: np.random.Generator,
    *,
    facing_point: Array,
    visible: VisibilityFn | None,
    tilt_max_deg: float,
    roll_max_deg: float,
    exclude: Array | None,
    min_separation_m: float,
    batch: int,
    max_draws: int,
) -> PoseSet:
    pos_l, rot_l, q_l = [], [], []
    rejected: dict[str, int] = {}
    drawn = 0
    have = 0
    while have < n:
        if drawn >= max_draws:
            raise TooFewPointsError(
                f"region {region.name}: only {have} of {n} feasible poses after {drawn} draws "
                f"(rejected: {rejected}); move the sensor (facing_point), lower tilt_max_deg "
                "or raise max_draws"
            )
        m = min(batch, max_draws - drawn)
        pos, rot = draw_targets(
            region,
            m,
            rng,
            facing_point=facing_point,
            tilt_max_deg=tilt_max_deg,
            roll_max_deg=roll_max_deg,
        )
        drawn += m
        keep = np.ones(m, dtype=bool)
        if exclude is not None and exclude.size:
            dist = np.linalg.norm(pos[:, None, :] - exclude[None], axis=2).min(axis=1)
            far = dist >= min_separation_m
            rejected["too close to a calibration point"] = rejected.get(
                "too close to a calibration point", 0
            ) + int(np.sum(~far))
            keep &= far
        if not np.any(keep):
            continue
        q, ok, reasons = feasible_poses(
            model, pos[keep], rot[keep], visible=visible, seed=default_seed(pos[keep])
        )
        for r in reasons[~ok]:
            key = _normalise_reason(str(r))
            rejected[key] = rejected.get(key, 0) + 1
        pos_l.append(pos[keep][ok])
        rot_l.append(rot[keep][ok])
        q_l.append(q[ok])
        have += int(np.sum(ok))
    positions = np.concatenate(pos_l)[:n]
    rotations = np.concatenate(rot_l)[:n]
    qs = np.concatenate(q_l)[:n]
    return PoseSet(name, positions, rotations, qs, drawn, rejected)


def calibration_poses(
    model: KinematicModel,
    rng: np.random.Generator,
    *,
    facing_point: ArrayLike,
    visible: VisibilityFn | None = None,
    n: int = 60,
    n_candidates: int = 240,
    planner: bool = True,
    planner_model: KinematicModel | None = None,
    tilt_max_deg: float = 20.0,
    roll_max_deg: float = 90.0,
    max_draws: int = 5000,
    n_random: int = 50,
) -> tuple[PoseSet, PlanResult | None, PoseSet]:
    """The calibration poses in region O.

    Args:
        model: the controller's nominal model (IK), base frame.
        rng: the random generator.
        facing_point: ``(3,)`` tracker position in the base frame (m).
        visible: the tracker's visibility (:func:`tracker_visibility`); ``None`` skips it.
        n: poses wanted (the paper: 60).
        n_candidates: feasible candidates drawn for the planner (``>= n``).
        planner: choose by D-optimality (:func:`plan_poses`); otherwise the first ``n``
            feasible random candidates (the planner's statistics are still computed).
        planner_model: linearisation model of the planner (default ``model``).
        tilt_max_deg: tool tilt from the line of sight (deg).
        roll_max_deg: tool roll (deg).
        max_draws: give up after this many drawn targets.
        n_random: random subsets for the planner's comparison.

    Returns:
        ``(chosen, plan, candidates)``.
    """
    if n_candidates < n:
        raise ScenarioInputError(f"n_candidates ({n_candidates}) must be >= n ({n})")
    fp = np.asarray(facing_point, dtype=np.float64)
    cands = _collect(
        "calibration candidates",
        model,
        REGIONS["O"],
        int(n_candidates),
        rng,
        facing_point=fp,
        visible=visible,
        tilt_max_deg=tilt_max_deg,
        roll_max_deg=roll_max_deg,
        exclude=None,
        min_separation_m=0.0,
        batch=max(int(1.15 * n_candidates), 64),
        max_draws=max_draws,
    )
    plan = plan_poses(planner_model or model, cands.q, n, rng, n_random=n_random)
    idx = plan.indices if planner else np.arange(n)
    return cands.subset(idx, "calibration"), plan, cands


def region_test_poses(
    model: KinematicModel,
    region: Region | str,
    rng: np.random.Generator,
    *,
    facing_point: ArrayLike,
    visible: VisibilityFn | None = None,
    n: int = 60,
    exclude: ArrayLike | None = None,
    min_separation_m: float = 0.010,
    tilt_max_deg: float = 20.0,
    roll_max_deg: float = 90.0,
    max_draws: int = 3000,
) -> PoseSet:
    """``n`` feasible random test poses in a region, away from the calibration points.

    Args:
        model: the controller's model used to command them (nominal or calibrated).
        region: a :class:`Region` or its name in :data:`REGIONS`.
        rng: the random generator.
        facing_point: ``(3,)`` tracker position in the base frame (m).
        visible: visibility callable or ``None``.
        n: poses wanted (the paper: 60).
        exclude: ``(M, 3)`` calibration positions (m) the test points must keep away from.
        min_separation_m: minimum distance to any excluded point (m).
        tilt_max_deg: tool tilt from the line of sight (deg).
        roll_max_deg: tool roll (deg).
        max_draws: give up after this many drawn targets.

    Returns:
        The :class:`PoseSet`, named after the region.
    """
    reg = REGIONS[region] if isinstance(region, str) else region
    ex = None if exclude is None else np.atleast_2d(np.asarray(exclude, dtype=np.float64))
    return _collect(
        reg.name,
        model,
        reg,
        int(n),
        rng,
        facing_point=np.asarray(facing_point, dtype=np.float64),
        visible=visible,
        tilt_max_deg=tilt_max_deg,
        roll_max_deg=roll_max_deg,
        exclude=ex,
        min_separation_m=min_separation_m,
        batch=max(int(1.5 * n), 32),
        max_draws=max_draws,
    )


def tracker_visibility(robot: SimRobot, tracker: LaserTracker) -> VisibilityFn:
    """A :data:`VisibilityFn` asking the tracker itself (line of sight, acceptance, range).

    Calls :meth:`sim.tracker.LaserTracker.visibility` (the test its ``measure`` applies; no
    random numbers are drawn, no readings simulated) and returns its ``valid`` flags and
    ``reasons``.
    """

    def visible(q: Array) -> tuple[NDArray[np.bool_], NDArray[np.str_]]:
        valid, reasons, _ = tracker.visibility(robot, q)
        return np.asarray(valid, dtype=bool), np.asarray(reasons, dtype=str)

    return visible
