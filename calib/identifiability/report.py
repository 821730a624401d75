"""What the identifiability analysis reports: rank, conditioning, deficient groups, O1..O5.

The indices and the analysis are defined in :mod:`calib.identifiability`, where all these names
are public.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["DeficientGroup", "IdentifiabilityReport", "Observability"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Observability:
    """Observability indices of a pose set (see module docstring). All on the length-scaled J."""

    O1: float
    O2: float
    O3: float
    O4: float
    O5: float
    characteristic_length_m: float


@dataclass(frozen=True)
class DeficientGroup:
    """Parameters that move the target along fewer independent directions than their count.

    Attributes:
        parameters: the names involved.
        n_independent: how many independent directions they span together.
        dependencies: one text line per dependent column, e.g. ``"d3 = +1.0000 * d2"``
            meaning ``J[:, d3] = 1.0 J[:, d2]`` in physical units.
        identifiable_combinations: the combinations the data determine, in D-H terms.
        explanation: why (parallel axes, last link against the flange offset, ...).
    """

    parameters: tuple[str, ...]
    n_independent: int
    dependencies: tuple[str, ...]
    identifiable_combinations: tuple[str, ...]
    explanation: str


@dataclass(frozen=True)
class IdentifiabilityReport:
    """Rank and conditioning of one parameter set on one pose set.

    Attributes:
        parameter_names: the parameters analysed, in column order.
        n_parameters: their number ``p``.
        n_poses: ``N``.
        rank: numerical rank of the scaled Jacobian (pivoted-QR and SVD agree).
        singular_values: of the unit-column-norm scaled Jacobian, descending (``p`` values).
        condition_number: ``s_1 / s_p`` of the scaled Jacobian (``inf`` when rank deficient).
        condition_number_identifiable: ``s_1 / s_r`` over the identifiable subspace.
        kept: a maximal independent subset (pivoted-QR order), the minimal parameter set.
        unidentifiable: the columns QR removes as dependent on the kept ones.
        groups: the deficient groups, named and explained.
        observability: indices O1..O5 of the kept set.
        null_space: ``(p, p - r)`` orthonormal basis of unobservable directions (scaled units).
    """

    parameter_names: tuple[str, ...]
    n_parameters: int
    n_poses: int
    rank: int
    singular_values: Array
    condition_number: float
    condition_number_identifiable: float
    kept: tuple[str, ...]
    unidentifiable: tuple[str, ...]
    groups: tuple[DeficientGroup, ...]
    observability: Observability
    null_space: Array

    @property
    def rank_deficiency(self) -> int:
        """``p - rank``."""
        return self.n_parameters - self.rank

    def summary(self) -> str:
        """Text report: rank, conditioning, observability, and every deficiency explained."""
        o = self.observability
        lines = [
            f"identifiability: {self.n_parameters} parameters, {self.n_poses} poses, "
            f"rank {self.rank} of {self.n_parameters}"
            + (f" (deficient by {self.rank_deficiency})" if self.rank_deficiency else " (full)"),
            f"  condition number of the scaled Jacobian: {self.condition_number:.4g}"
            f" (identifiable subspace: {self.condition_number_identifiable:.4g})",
            f"  observability (L = {o.characteristic_length_m:g} m): O1 {o.O1:.4g}, O2 {o.O2:.4g},"
            f" O3 {o.O3:.4g}, O4 {o.O4:.4g}, O5 {o.O5:.4g}",
        ]
        if self.groups:
            lines.append("  not identifiable separately:")
        for g in self.groups:
            lines.append(
                f"   - {', '.join(g.parameters)}: {len(g.parameters)} parameters, "
                f"{g.n_independent} independent direction(s). {g.explanation}"
            )
            for dep in g.dependencies:
                lines.append(f"       {dep}")
            if g.identifiable_combinations:
                lines.append("       identifiable: " + "; ".join(g.identifiable_combinations))
        if self.unidentifiable:
            lines.append("  removed for a minimal set: " + ", ".join(self.unidentifiable))
        return "\n".join(lines)


def _observability(jl: Array, rank: int, n_poses: int, length: float) -> Observability:
    s = np.linalg.svd(jl, compute_uv=False)[:rank]
    if rank == 0 or s[-1] <= 0:
        return Observability(0.0, 0.0, 0.0, 0.0, 0.0, length)
    return Observability(
        O1=float(np.exp(np.mean(np.log(s))) / np.sqrt(n_poses)),
        O2=float(s[-1] / s[0]),
        O3=float(s[-1]),
        O4=float(s[-1] ** 2 / s[0]),
        O5=float(1.0 / np.sum(1.0 / s)),
        characteristic_length_m=length,
    )
