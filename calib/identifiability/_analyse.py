"""The analysis: :func:`analyse`, :func:`compare_pose_sets`, :func:`full_jacobian`.

The analysis is described in :mod:`calib.identifiability`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from calib.identifiability._groups import _deficient_groups, _kept_columns
from calib.identifiability.errors import IdentifiabilityError
from calib.identifiability.parameter_names import (
    candidate_parameters,
    full_parameter_names,
    is_angle,
    paper_parameters,
)
from calib.identifiability.report import (
    IdentifiabilityReport,
    _observability,
)
from calib.kinematics import KinematicModel

__all__ = ["analyse", "compare_pose_sets", "full_jacobian"]

Array = NDArray[np.float64]


def full_jacobian(model: KinematicModel, q: ArrayLike, target_offset: ArrayLike) -> Array:
    """``(N, 3, 5 n + 9)`` derivative of the target position w.r.t. :func:`full_parameter_names`.

    Columns: link parameters and base (left perturbation) from
    :meth:`KinematicModel.parameter_jacobian`, then the flange offset (``R_ref_flange``).
    """
    pj = model.parameter_jacobian(q, target_offset)
    oj = model.offset_jacobian(q)
    if pj.ndim == 2:
        pj, oj = pj[None], oj[None]
    return np.concatenate([pj, oj], axis=2)


def column_indices(model: KinematicModel, names: Sequence[str]) -> NDArray[np.intp]:
    full = full_parameter_names(model)
    lookup = {n: i for i, n in enumerate(full)}
    bad = [n for n in names if n not in lookup]
    if bad:
        raise IdentifiabilityError(
            f"parameters {bad} are unknown; valid names are {list(full)} (theta/d/a/alpha/beta "
            "with a 1-based link index, base_rx..base_tz, tx, ty, tz)"
        )
    if len(set(names)) != len(names):
        raise IdentifiabilityError(f"parameters contain duplicates: {list(names)}")
    return np.array([lookup[n] for n in names], dtype=np.intp)


def _parameter_set(model: KinematicModel, parameters: Sequence[str] | str) -> tuple[str, ...]:
    """The names a preset (``paper``, ``candidates``, ``candidates+base``) or a list gives."""
    if not isinstance(parameters, str):
        return tuple(parameters)
    if parameters == "paper":
        return paper_parameters(model)
    if parameters == "candidates":
        return candidate_parameters(model)
    if parameters == "candidates+base":
        return candidate_parameters(model, estimate_base=True)
    raise IdentifiabilityError(
        f"parameters={parameters!r} is not a preset; use 'paper', 'candidates', "
        "'candidates+base' or a list of names"
    )


def analyse(
    model: KinematicModel,
    q: ArrayLike,
    target_offset: ArrayLike,
    parameters: Sequence[str] | str = "paper",
    *,
    rank_rtol: float = 1e-6,
    characteristic_length_m: float = 1.0,
    jacobian: ArrayLike | None = None,
) -> IdentifiabilityReport:
    """Rank, conditioning and unidentifiable combinations of a parameter set on a pose set.

    Args:
        model: the kinematic model to linearise about (reference frame = measurement frame).
        q: ``(N, n)`` joint angles, rad.
        target_offset: ``(3,)`` target point on the flange, flange frame, m.
        parameters: parameter names (see :func:`full_parameter_names`), or ``"paper"`` (the
            paper's 27 with a fixed base), ``"candidates"`` (rows + offset) or
            ``"candidates+base"`` (rows + base + offset).
        rank_rtol: a unit-norm column whose part orthogonal to the kept columns is at most
            this (and a pivot ``|R_ii| <= rank_rtol |R_00|``) counts as dependent.
        characteristic_length_m: ``L`` scaling angle columns for O1..O5 (m).
        jacobian: optional precomputed, possibly whitened ``(3N, p)`` Jacobian of exactly these
            parameters (used by the identifier with its GLS weights).

    Returns:
        An :class:`IdentifiabilityReport`.

    Raises:
        IdentifiabilityError: unknown parameter names, bad shapes, non-positive tolerances.
    """
    names = _parameter_set(model, parameters)
    if not rank_rtol > 0:
        raise IdentifiabilityError(f"rank_rtol must be > 0, got {rank_rtol}")
    if not characteristic_length_m > 0:
        raise IdentifiabilityError(
            f"characteristic_length_m must be > 0 m, got {characteristic_length_m}"
        )
    idx = column_indices(model, names)
    if jacobian is None:
        qq, _ = model.check_q(q)
        j = full_jacobian(model, qq, target_offset)[:, :, idx].reshape(-1, len(idx))
        n_poses = qq.shape[0]
    else:
        j = np.asarray(jacobian, dtype=np.float64)
        if j.ndim != 2 or j.shape[1] != len(idx) or j.shape[0] % 3:
            raise IdentifiabilityError(f"jacobian must be (3N, {len(idx)}), got {j.shape}")
        n_poses = j.shape[0] // 3
    p = len(idx)
    norms = np.linalg.norm(j, axis=0)
    zero_cols = norms <= 1e-300
    safe = np.where(zero_cols, 1.0, norms)
    js = j / safe
    _, sv, vt = np.linalg.svd(js, full_matrices=False)
    if vt.shape[0] < p:  # fewer rows than columns: complete the basis
        vt = np.linalg.svd(js, full_matrices=True)[2]
        sv = np.concatenate([sv, np.zeros(p - sv.size)])
    kept_list, dep_list = _kept_columns(js, names, zero_cols, rank_rtol)
    rank = len(kept_list)
    kept_idx = np.array(kept_list, dtype=np.intp)
    dep_idx = np.array(dep_list, dtype=np.intp)
    groups = _deficient_groups(model, names, js, safe, kept_idx, dep_idx)
    null = vt[rank:].T
    scale_l = np.array([characteristic_length_m if is_angle(nm) else 1.0 for nm in names])
    jl = j[:, kept_idx] / scale_l[kept_idx]
    obs = _observability(jl, rank, n_poses, characteristic_length_m)
    cond = float(sv[0] / sv[-1]) if rank == p and sv[-1] > 0 else float("inf")
    cond_id = float(sv[0] / sv[rank - 1]) if rank else float("inf")
    sv.setflags(write=False)
    null.setflags(write=False)
    return IdentifiabilityReport(
        parameter_names=tuple(names),
        n_parameters=p,
        n_poses=n_poses,
        rank=rank,
        singular_values=sv,
        condition_number=cond,
        condition_number_identifiable=cond_id,
        kept=tuple(names[i] for i in kept_idx),
        unidentifiable=tuple(names[i] for i in dep_idx),
        groups=tuple(groups),
        observability=obs,
        null_space=null,
    )


def compare_pose_sets(
    model: KinematicModel,
    pose_sets: Mapping[str, ArrayLike],
    target_offset: ArrayLike,
    parameters: Sequence[str] | str = "candidates",
    *,
    characteristic_length_m: float = 1.0,
) -> tuple[dict[str, IdentifiabilityReport], str]:
    """Analyse several pose sets on the same parameters and tabulate them.

    Args:
        model: linearisation model.
        pose_sets: name -> ``(N, n)`` joint angles (rad).
        target_offset: ``(3,)`` flange point, m.
        parameters: as in :func:`analyse`.
        characteristic_length_m: ``L`` for O1..O5.

    Returns:
        ``(reports, table)``: the reports by name and an aligned text table (rank, condition
        number of the identifiable subspace, O1..O5), larger O means better observability.
    """
    if not pose_sets:
        raise IdentifiabilityError(
            "pose_sets is empty; give at least one name -> (N, 6) joint angles"
        )
    reports = {
        k: analyse(
            model, v, target_offset, parameters, characteristic_length_m=characteristic_length_m
        )
        for k, v in pose_sets.items()
    }
    head = f"{'pose set':<16} {'N':>4} {'rank':>5} {'cond':>10} " + " ".join(
        f"{o:>10}" for o in ("O1", "O2", "O3", "O4", "O5")
    )
    lines = [head]
    for k, r in reports.items():
        o = r.observability
        lines.append(
            f"{k:<16} {r.n_poses:>4d} {r.rank:>5d} {r.condition_number_identifiable:>10.4g} "
            f"{o.O1:>10.4g} {o.O2:>10.4g} {o.O3:>10.4g} {o.O4:>10.4g} {o.O5:>10.4g}"
        )
    return reports, "\n".join(lines)
