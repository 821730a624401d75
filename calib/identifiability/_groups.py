"""Which columns the data determine, and the dependencies of the others in D-H terms.

:func:`_kept_columns` chooses a maximal independent set of unit-norm Jacobian columns in the
priority order (target offset, D-H rows, base frame) and checks its size against the rank of
QR with column pivoting (Businger and Golub 1965); :func:`_deficient_groups` expresses each
dependent column in the kept ones (``J_s[:, j] = J_s[:, kept] c_j``) and joins the columns so
related into named, explained groups (:mod:`calib.identifiability`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import scipy.linalg
from numpy.typing import NDArray

from calib.identifiability.parameter_names import OFFSET_PARAMETER_NAMES
from calib.identifiability.report import DeficientGroup
from calib.kinematics import KinematicModel
from calib.units import to_deg

__all__: list[str] = []

Array = NDArray[np.float64]


def _priority_order(names: Sequence[str]) -> list[int]:
    """Column priority for keeping: target offset, then D-H rows, then the base frame.

    The flange point is what the user mounted and can check with a ruler; a base parameter
    that duplicates ``theta1`` or ``d1`` is the one to drop.
    """

    def rank_of(i: int) -> tuple[int, int]:
        nm = names[i]
        if nm in OFFSET_PARAMETER_NAMES:
            return (0, i)
        if nm.startswith("base_"):
            return (2, i)
        return (1, i)

    return sorted(range(len(names)), key=rank_of)


def _explain(model: KinematicModel, names: Sequence[str]) -> str:
    n = model.n_joints
    s = set(names)
    parts = []
    offs = [x for x in names if x in OFFSET_PARAMETER_NAMES]
    last = [x for x in names if x.endswith(str(n)) and not x.startswith("base")]
    if offs and last:
        parts.append(
            f"link {n}'s {', '.join(last)} overlap the target offset on the flange "
            f"({', '.join(offs)}): a position-only measurement sees one point of link {n}, "
            "3 directions in all"
        )
    for i in range(1, n):
        if f"d{i}" in s and f"d{i + 1}" in s and abs(np.sin(model.dh[i - 1, 3])) < 1e-6:
            parts.append(
                f"axes {i} and {i + 1} are parallel (alpha{i} = "
                f"{to_deg(model.dh[i - 1, 3]):.1f} deg): d{i} and d{i + 1} both slide "
                f"along the same direction, only their sum is seen; use Hayati's beta{i}"
            )
    if "base_rz" in s and "theta1" in s:
        parts.append("a base rotation about axis 1 is the same as theta1")
    if "base_tz" in s and "d1" in s:
        parts.append("a base translation along axis 1 is the same as d1")
    if not parts:
        parts.append("the pose set does not excite these independently (add varied poses)")
    return "; ".join(parts) + "."


def _fmt_coef(c: float) -> str:
    return f"{c:+.4g}"


def _kept_columns(
    js: Array, names: Sequence[str], zero_cols: NDArray[np.bool_], rank_rtol: float
) -> tuple[list[int], list[int]]:
    """The kept and the dependent columns of the unit-norm Jacobian ``js``, by index.

    Rank from pivoted QR (Businger-Golub), then the dependent columns chosen by QR with
    pivoting restricted to the priority order: a column is kept when its part orthogonal to the
    columns kept before it exceeds ``rank_rtol`` (unit-norm columns, two Gram-Schmidt passes).
    """
    order = _priority_order(names)
    basis = np.zeros((js.shape[0], 0))
    kept_list: list[int] = []
    dep_list: list[int] = []
    for i in order:
        v = js[:, i].copy()
        for _ in range(2):
            v -= basis @ (basis.T @ v)
        nv = np.linalg.norm(v)
        if nv > rank_rtol and not zero_cols[i]:
            basis = np.column_stack([basis, v / nv])
            kept_list.append(int(i))
        else:
            dep_list.append(int(i))
    _, r_mat, _ = scipy.linalg.qr(js, mode="economic", pivoting=True)
    diag = np.abs(np.diag(r_mat))
    rank_qr = int(np.sum(diag > rank_rtol * diag[0])) if diag.size and diag[0] > 0 else 0
    rank = len(kept_list)
    if rank_qr != rank:
        # Borderline numerical rank: trust the stricter of the two.
        rank = min(rank, rank_qr)
        while len(kept_list) > rank:
            dep_list.append(kept_list.pop())
    return kept_list, dep_list


def _deficient_groups(
    model: KinematicModel,
    names: Sequence[str],
    js: Array,
    safe: Array,
    kept_idx: NDArray[np.intp],
    dep_idx: NDArray[np.intp],
) -> list[DeficientGroup]:
    """The dependent columns in the kept ones (physical units), joined into explained groups.

    ``safe`` holds the column norms the unit-norm ``js`` was divided by.
    """
    rank = kept_idx.size
    p = len(names)
    parent = list(range(p))

    def find(a: int) -> int:
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    dep_lines: dict[int, tuple[str, tuple[str, ...]]] = {}
    for jd in dep_idx:
        if rank:
            c = np.linalg.lstsq(js[:, kept_idx], js[:, jd], rcond=None)[0]
        else:
            c = np.zeros(0)
        phys = c * safe[jd] / safe[kept_idx] if rank else c
        big = np.flatnonzero(np.abs(c) > 1e-6)
        terms = [f"{_fmt_coef(phys[k])} * J[{names[kept_idx[k]]}]" for k in big]
        combos = tuple(f"{names[kept_idx[k]]} {_fmt_coef(phys[k])} * {names[jd]}" for k in big)
        line = f"J[{names[jd]}] = " + (" ".join(terms) if terms else "0 (no effect on the target)")
        dep_lines[int(jd)] = (line, combos)
        for k in big:
            ra, rb = find(int(jd)), find(int(kept_idx[k]))
            parent[ra] = rb
    comps: dict[int, list[int]] = {}
    for jd in dep_idx:
        comps.setdefault(find(int(jd)), [])
    for i in range(p):
        root = find(i)
        if root in comps:
            comps[root].append(i)
    groups = []
    kept_names = {names[k] for k in kept_idx}
    for members in comps.values():
        members.sort()
        gnames = tuple(names[i] for i in members)
        deps = [int(jd) for jd in dep_idx if int(jd) in members]
        lines = tuple(dep_lines[jd][0] for jd in deps)
        combos: tuple[str, ...] = ()
        if len(deps) == 1 and len(members) == 2:
            combos = dep_lines[deps[0]][1]
        else:
            combos = (
                f"{len(members) - len(deps)} independent combination(s) of "
                f"{', '.join(gnames)} (kept as {', '.join(n for n in gnames if n in kept_names)})",
            )
        groups.append(
            DeficientGroup(
                parameters=gnames,
                n_independent=len(members) - len(deps),
                dependencies=lines,
                identifiable_combinations=combos,
                explanation=_explain(model, gnames),
            )
        )
    return groups
