"""The D-optimal pose planner: choose ``n`` of ``K`` feasible candidate poses.

From ``K`` feasible candidates choose ``n`` maximising the D-optimality criterion
``log det(J_S^T J_S)`` of the identification Jacobian restricted to the identifiable parameters
(:func:`calib.identifiability.analyse` picks them; angle columns scaled by a characteristic
length ``L``). Greedy forward selection using the matrix determinant lemma,
``log det(M + J_k^T J_k) = log det M + log det(I_3 + J_k M^-1 J_k^T)``, followed by Fedorov
exchange passes (swap a chosen pose for a candidate while the criterion rises). Its gain over a
random choice is reported as the ratio of O1 (the product-of-singular-values index of Borm and
Menq, normalised per pose) and of the identifiable-subspace condition number, against the median
of random ``n``-subsets of the same candidates.

The random subsets take a :class:`numpy.random.Generator`; the same seed gives the same plan.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from calib.identifiability import analyse, full_jacobian, full_parameter_names, is_angle
from calib.kinematics import KinematicModel
from models.kr5_arc import SMR_OFFSET
from scenarios.errors import ScenarioInputError

__all__ = ["PlanResult", "plan_poses"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class PlanResult:
    """Result of :func:`plan_poses`.

    Attributes:
        indices: ``(n,)`` chosen candidate indices, sorted.
        parameters: the identifiable parameters the criterion was computed on.
        log_det: ``log det(J_S^T J_S)`` of the chosen set (length-scaled J).
        o1: O1 index of the chosen set (:mod:`calib.identifiability`).
        condition_number: identifiable-subspace condition number of the chosen set.
        random_o1_median: median O1 of ``n_random`` random subsets.
        random_condition_median: their median condition number.
        random_log_det_median: their median log det.
        n_candidates: candidates offered.
        exchanges: swaps made by the exchange passes.
    """

    indices: NDArray[np.intp]
    parameters: tuple[str, ...]
    log_det: float
    o1: float
    condition_number: float
    random_o1_median: float
    random_condition_median: float
    random_log_det_median: float
    n_candidates: int
    exchanges: int

    @property
    def o1_gain(self) -> float:
        """O1 of the plan over the random median (> 1: better observability)."""
        return self.o1 / self.random_o1_median

    @property
    def condition_gain(self) -> float:
        """Random median condition number over the plan's (> 1: better conditioned)."""
        return self.random_condition_median / self.condition_number

    def summary(self) -> str:
        """One paragraph for the report."""
        return (
            f"pose planner (D-optimal, greedy + exchange, {len(self.parameters)} identifiable "
            f"parameters): {self.indices.size} of {self.n_candidates} candidates; "
            f"O1 {self.o1:.4g} vs {self.random_o1_median:.4g} for the median random choice "
            f"(x{self.o1_gain:.2f}); condition number {self.condition_number:.4g} vs "
            f"{self.random_condition_median:.4g} (x{self.condition_gain:.2f} better); "
            f"{self.exchanges} exchanges"
        )


def plan_poses(
    model: KinematicModel,
    q_candidates: ArrayLike,
    n: int,
    rng: np.random.Generator,
    *,
    p_flange: ArrayLike = SMR_OFFSET,
    parameters: Sequence[str] | str = "candidates",
    characteristic_length_m: float = 1.0,
    n_random: int = 50,
    max_exchange_passes: int = 3,
) -> PlanResult:
    """Choose ``n`` of the candidate poses by D-optimality (module docstring).

    Args:
        model: linearisation model (nominal, base frame; a Hayati model for the default set).
        q_candidates: ``(K, 6)`` feasible joint commands, rad, ``K >= n``.
        n: how many to choose.
        rng: for the random comparison subsets.
        p_flange: the measured point on the flange (m).
        parameters: parameter set as in :func:`calib.identifiability.analyse`; only the
            identifiable ones (its ``kept``) enter the criterion.
        characteristic_length_m: ``L`` multiplying angle columns (m).
        n_random: random subsets for the comparison.
        max_exchange_passes: Fedorov exchange passes after the greedy start.

    Returns:
        :class:`PlanResult`.
    """
    q = np.asarray(q_candidates, dtype=np.float64)
    if q.ndim != 2 or q.shape[1] != model.n_joints:
        raise ScenarioInputError(f"q_candidates must be (K, {model.n_joints}) rad, got {q.shape}")
    k_total = q.shape[0]
    if int(n) != n or not 1 <= n <= k_total:
        raise ScenarioInputError(
            f"n must be an integer in [1, {k_total}] (the candidates), got {n}"
        )
    if n_random < 1:
        raise ScenarioInputError(f"n_random must be >= 1, got {n_random}")
    names, jac = _identifiable_jacobian(model, q, p_flange, parameters, characteristic_length_m)
    p = jac.shape[2]
    if n * 3 < p:
        raise ScenarioInputError(
            f"n = {n} poses give {3 * n} equations for {p} identifiable parameters; choose more"
        )
    info_k = np.einsum("kai,kaj->kij", jac, jac)
    ridge = 1e-10 * float(np.trace(info_k.sum(axis=0))) / p
    chosen, m_mat, avail = _greedy(jac, info_k, ridge, int(n))
    exchanges = _exchange(jac, info_k, chosen, m_mat, avail, max_exchange_passes)
    sel = np.sort(np.array(chosen, dtype=np.intp))
    o1, cond, logdet = _metrics(jac, sel)
    rand = np.array(
        [
            _metrics(jac, np.sort(rng.choice(k_total, size=int(n), replace=False)))
            for _ in range(n_random)
        ]
    )
    return PlanResult(
        indices=sel,
        parameters=tuple(names),
        log_det=logdet,
        o1=o1,
        condition_number=cond,
        random_o1_median=float(np.median(rand[:, 0])),
        random_condition_median=float(np.median(rand[:, 1])),
        random_log_det_median=float(np.median(rand[:, 2])),
        n_candidates=k_total,
        exchanges=exchanges,
    )


def _identifiable_jacobian(
    model: KinematicModel,
    q: Array,
    p_flange: ArrayLike,
    parameters: Sequence[str] | str,
    characteristic_length_m: float,
) -> tuple[tuple[str, ...], Array]:
    """The identifiable parameters and the candidates' length-scaled Jacobian ``(K, 3, p)``.

    Angle columns are divided by ``characteristic_length_m`` (m), so every column is a length.
    """
    full = analyse(model, q, p_flange, parameters, characteristic_length_m=characteristic_length_m)
    names = full.kept
    lookup = {nm: i for i, nm in enumerate(full_parameter_names(model))}
    idx = np.array([lookup[nm] for nm in names], dtype=np.intp)
    scale = np.array([characteristic_length_m if is_angle(nm) else 1.0 for nm in names])
    return names, full_jacobian(model, q, p_flange)[:, :, idx] / scale


def _gains(jac: Array, m_inv: Array) -> Array:
    """Per candidate ``log det(I_3 + J_k M^-1 J_k^T)``: the criterion's rise if it is added."""
    s = (jac @ m_inv) @ jac.transpose(0, 2, 1) + np.eye(3)
    return np.linalg.slogdet(s)[1]


def _greedy(
    jac: Array, info_k: Array, ridge: float, n: int
) -> tuple[list[int], Array, NDArray[np.bool_]]:
    """Greedy forward selection of ``n`` candidates, each the one that raises log det most.

    Returns:
        ``(chosen indices, information matrix M of the chosen, still-available mask)``; ``M``
        starts at ``ridge * I`` so that it is invertible before ``p / 3`` poses are chosen.
    """
    chosen: list[int] = []
    m_mat = ridge * np.eye(jac.shape[2])
    avail = np.ones(jac.shape[0], dtype=bool)
    for _ in range(n):
        g = _gains(jac, np.linalg.inv(m_mat))
        g[~avail] = -np.inf
        best = int(np.argmax(g))
        chosen.append(best)
        avail[best] = False
        m_mat = m_mat + info_k[best]
    return chosen, m_mat, avail


def _exchange(
    jac: Array,
    info_k: Array,
    chosen: list[int],
    m_mat: Array,
    avail: NDArray[np.bool_],
    max_passes: int,
) -> int:
    """Fedorov exchange passes: swap a chosen pose for a better candidate while log det rises.

    Updates ``chosen`` and ``avail`` in place and returns the number of swaps made.
    """
    exchanges = 0
    for _ in range(max_passes):
        improved = False
        for pos_i in range(len(chosen)):
            i = chosen[pos_i]
            m_minus = m_mat - info_k[i]
            g = _gains(jac, np.linalg.inv(m_minus))
            g_i = g[i]
            g[~avail] = -np.inf
            best = int(np.argmax(g))
            if g[best] > g_i + 1e-9:
                chosen[pos_i] = best
                avail[best] = False
                avail[i] = True
                m_mat = m_minus + info_k[best]
                exchanges += 1
                improved = True
        if not improved:
            break
    return exchanges


def _metrics(jac: Array, ids: NDArray[np.intp]) -> tuple[float, float, float]:
    """O1, condition number and log det of the poses ``ids``.

    O1 and the identifiable-subspace condition number as :mod:`calib.identifiability` defines
    them (length-scaled J for O1, unit-column-norm J for the condition number).
    """
    p = jac.shape[2]
    js = jac[ids].reshape(-1, p)
    sv = np.linalg.svd(js, compute_uv=False)
    o1_val = float(np.exp(np.mean(np.log(sv))) / np.sqrt(ids.size))
    jn = js / np.linalg.norm(js, axis=0)
    svn = np.linalg.svd(jn, compute_uv=False)
    return o1_val, float(svn[0] / svn[-1]), float(2.0 * np.sum(np.log(sv)))
