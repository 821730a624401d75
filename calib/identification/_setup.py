"""The identification problem before it is solved: checked data, start model, parameter set.

:func:`_prepare` checks a dataset against the options (the errors name what is wrong);
:func:`_setup` builds the start model (Hayati rows for ``default``, :func:`hayati_model`), the
candidate parameters, the identifiability analysis and the estimated set, in the frame the
solver works in (:mod:`calib.identification`, "Base frame").
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from calib import transforms as tf
from calib.identifiability import (
    IdentifiabilityReport,
    analyse,
    candidate_parameters,
    column_indices,
    paper_parameters,
)
from calib.identification._solvers import _Problem, _whitening
from calib.identification.options import IdentificationError, IdentifyOptions
from calib.identification.result import RemovedParameter
from calib.kinematics import KinematicModel

if TYPE_CHECKING:
    from calib.io.dataset import Dataset

__all__ = ["hayati_model"]

Array = NDArray[np.float64]


def hayati_model(model: KinematicModel, *, parallel_tol: float = 1e-3) -> KinematicModel:
    """Switch rows with (nearly) parallel next axes to Hayati rows (``beta_i`` instead of ``d_i``).

    Row ``i`` (1-based, ``i < n``) is switched when ``|sin alpha_i| < parallel_tol``: then axes
    ``i`` and ``i+1`` are parallel to within ``parallel_tol`` rad and standard D-H's ``d_i`` is
    ill defined. Rows already Hayati stay so; ``beta`` keeps its value.
    """
    flags = list(model.hayati)
    for i in range(model.n_joints - 1):
        if abs(np.sin(model.dh[i, 3])) < parallel_tol:
            flags[i] = True
    return model.with_(hayati=tuple(flags))


@dataclass
class _Data:
    """Validated inputs of one identification (SI units, the dataset's frame)."""

    q: Array
    y: Array
    winv: Array | None
    offset: Array
    frame: str
    estimate_base: bool


def _prepare(dataset: Dataset, model: KinematicModel, method: str, opts: IdentifyOptions) -> _Data:
    q, _ = model.check_q(dataset.q, enforce_limits=opts.enforce_limits)
    y = np.asarray(dataset.points, dtype=np.float64)
    if y.shape != (q.shape[0], 3):
        raise IdentificationError(
            f"dataset.points must be ({q.shape[0]}, 3) m to match q, got {y.shape}"
        )
    if not np.all(np.isfinite(y)):
        bad = np.flatnonzero(~np.all(np.isfinite(y), axis=1))
        raise IdentificationError(
            f"dataset.points has NaN/inf at poses {bad[:10].tolist()}; drop missing "
            "measurements (Dataset.subset) before identifying"
        )
    off0 = opts.target_offset if opts.target_offset is not None else dataset.target_offset
    if off0 is None:
        raise IdentificationError(
            "target_offset is unknown: the dataset header has no target_offset_mm and no "
            "target_offset= option was given; pass the nominal flange point in metres"
        )
    off0 = np.asarray(off0, dtype=np.float64)
    if off0.shape != (3,) or not np.all(np.isfinite(off0)):
        raise IdentificationError(f"target_offset must be 3 finite values in m, got {off0}")
    frame = getattr(dataset, "frame", "base") or "base"
    estimate_base = method != "paper" and (
        frame != "base" if opts.estimate_base is None else bool(opts.estimate_base)
    )
    if frame != "base" and not estimate_base:
        raise IdentificationError(
            f"dataset points are in frame {frame!r} but the base is held fixed: register them "
            "into the robot base frame first, or use method='default' with estimate_base=True "
            "and model.base set to the registration"
        )
    if opts.base_pivot is not None and not estimate_base:
        raise IdentificationError(
            f"base_pivot={opts.base_pivot!r} applies only when the base is estimated "
            "(estimate_base=True, or a dataset frame other than 'base')"
        )
    use_cov = opts.weighted if method == "paper" else opts.use_covariance
    cov = dataset.cov if use_cov else None
    winv = None
    if cov is not None:
        cov = np.asarray(cov, dtype=np.float64)
        if cov.shape != (q.shape[0], 3, 3) or not np.all(np.isfinite(cov)):
            raise IdentificationError(
                f"dataset.cov must be finite ({q.shape[0]}, 3, 3) m^2, got {cov.shape}"
            )
        winv = _whitening(0.5 * (cov + cov.transpose(0, 2, 1)))
    return _Data(q, y, winv, off0, frame, estimate_base)


@dataclass
class _Setup:
    """The analysed problem: start model, candidates, estimated set, identifiability."""

    start: KinematicModel
    cand: tuple[str, ...]
    est: tuple[str, ...]
    removed: tuple[RemovedParameter, ...]
    ident: IdentifiabilityReport
    prob: _Problem
    shift: Array | None  # T_solve_data: the rigid change of frame the solver works in


def _setup(data: _Data, model: KinematicModel, method: str, opts: IdentifyOptions) -> _Setup:
    start = model if method == "paper" else hayati_model(model)
    # Base corrections in the start's base frame: the problem is solved in that frame (points
    # T0^-1 y, base I), where the solver's left perturbation of the base rotates about the
    # robot's base origin in its axes, so base_rz / base_tz are exactly theta1 / d1 whatever
    # the registration the start came from.
    shift = None
    y, winv = data.y, data.winv
    if data.estimate_base and (opts.base_pivot or "robot_base") == "robot_base":
        shift = tf.inverse(start.base)
        start = start.with_(base=np.eye(4))
        y = tf.apply(shift, y)
        if winv is not None:
            winv = winv @ shift[:3, :3].T
    cand = (
        paper_parameters(start)
        if method == "paper"
        else candidate_parameters(start, estimate_base=data.estimate_base)
    )
    cidx = column_indices(start, cand)
    prob = _Problem(q=data.q, y=y, winv=winv, idx=cidx, n=start.n_joints)
    j0 = prob.jacobian(start, data.offset).reshape(-1, cidx.size)
    ident = analyse(start, data.q, data.offset, cand, rank_rtol=opts.rank_rtol, jacobian=j0)
    explain = {}
    dep_text = {}
    for g in ident.groups:
        for nm in g.parameters:
            explain[nm] = g.explanation
        for line in g.dependencies:
            dep_text[line.split("]", 1)[0][2:]] = line
    if method == "paper":
        est = cand
        removed: tuple[RemovedParameter, ...] = ()
    else:
        est = tuple(c for c in cand if c in set(ident.kept))
        removed = tuple(
            RemovedParameter(nm, dep_text.get(nm, ""), explain.get(nm, ""))
            for nm in ident.unidentifiable
        )
    n_meas = 3 * data.q.shape[0]
    need = ident.rank if method == "paper" else len(est)
    if n_meas <= need:
        raise IdentificationError(
            f"{data.q.shape[0]} poses give {n_meas} equations for {need} identifiable "
            f"parameters: need at least {need // 3 + 1} poses (more, well spread, for a "
            "useful fit)"
        )
    prob.idx = column_indices(start, est)
    return _Setup(start, cand, est, removed, ident, prob, shift)
