"""Compensation: joint commands that reach Cartesian targets on the identified model.

The controller keeps its nominal model; after identification, the commands for target ``x_k``
are the inverse kinematics of the *identified* model, ``q_k = IK_identified(x_k)``, computed by
:func:`calib.ik.solve` with the identified flange point. Commanding the real robot with them
and measuring what it attains is the paper's check with its 60 corrected positions (Liu et al.
2016, sec. 4.2). Seeding each target from the nominal solution keeps the arm configuration the
user chose.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from calib import ik
from calib.errors import InvalidInputError
from calib.kinematics import KinematicModel
from calib.units import MDEG_PER_DEG, UM_PER_M, to_deg

__all__ = ["CompensationResult", "compensate"]

Array = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class CompensationResult:
    """Corrected joint commands.

    Attributes:
        q: ``(N, n)`` joint commands, rad.
        targets: ``(N, 3)`` the Cartesian targets, m (model reference frame).
        predicted: ``(N, 3)`` where the identified model puts the target with ``q``, m.
        position_error_m: ``(N,)`` ``|predicted - targets|`` (IK residual), m.
        converged: ``(N,)`` IK convergence flags.
        correction_rad: ``(N, n)`` ``q - seed`` when a nominal seed was given (else zeros).
        ik: the raw :class:`calib.ik.IKResult`.
    """

    q: Array
    targets: Array
    predicted: Array
    position_error_m: Array
    converged: NDArray[np.bool_]
    correction_rad: Array
    ik: Any

    def summary(self) -> str:
        """One line: targets, IK residual max (um), largest joint correction (mdeg)."""
        return (
            f"compensation of {self.targets.shape[0]} targets: IK residual max "
            f"{np.max(self.position_error_m) * UM_PER_M:.3f} um, all converged "
            f"{bool(np.all(self.converged))}, largest joint correction "
            f"{to_deg(np.max(np.abs(self.correction_rad))) * MDEG_PER_DEG:.3f} mdeg"
        )


def compensate(
    identified: KinematicModel | Any,
    targets: ArrayLike,
    target_offset: ArrayLike | None = None,
    *,
    seed: ArrayLike | None = None,
    **ik_options: Any,
) -> CompensationResult:
    """Joint commands that put the identified target point on each Cartesian target.

    Args:
        identified: an :class:`~calib.identification.Identification` (its ``model`` and
            ``target_offset`` are used) or a bare :class:`KinematicModel`.
        targets: ``(3,)`` or ``(N, 3)`` target positions, m, in the model's reference frame.
        target_offset: flange point, m (required with a bare model; overrides the
            identification's otherwise).
        seed: ``(n,)`` or ``(N, n)`` starting joint angles (rad), typically the nominal
            commands for the same targets, so that the configuration is kept.
        **ik_options: passed to :func:`calib.ik.solve` (``tol``, ``max_iter``,
            ``enforce_limits``, ``raise_unreachable``, ...).

    Returns:
        A :class:`CompensationResult`.

    Raises:
        calib.ik.UnreachableTargetError: a target out of reach of the identified model.
        ValueError: bad shapes or a missing target offset.
    """
    if isinstance(identified, KinematicModel):
        model = identified
        if target_offset is None:
            raise InvalidInputError("target_offset (m, flange frame) is required with a bare model")
        off = np.asarray(target_offset, dtype=np.float64)
    elif hasattr(identified, "model") and hasattr(identified, "target_offset"):
        model = identified.model
        off = np.asarray(
            identified.target_offset if target_offset is None else target_offset,
            dtype=np.float64,
        )
    else:
        raise InvalidInputError(
            f"identified must be a KinematicModel or an Identification, got {type(identified)}"
        )
    x = np.asarray(targets, dtype=np.float64)
    single = x.ndim == 1
    x2 = x[None] if single else x
    if x2.ndim != 2 or x2.shape[1] != 3 or not np.all(np.isfinite(x2)):
        raise InvalidInputError(f"targets must be finite (3,) or (N, 3) m, got shape {x.shape}")
    res = ik.solve(model, x2, off, seed=seed, **ik_options)
    q = np.atleast_2d(res.q)
    pred = model.point(q, off)
    err = np.linalg.norm(pred - x2, axis=1)
    if seed is not None:
        s = np.broadcast_to(np.asarray(seed, dtype=np.float64), q.shape)
        corr = q - s
    else:
        corr = np.zeros_like(q)
    conv = np.atleast_1d(np.asarray(res.converged, dtype=bool))
    return CompensationResult(
        q=q,
        targets=x2,
        predicted=pred,
        position_error_m=err,
        converged=conv,
        correction_rad=corr,
        ik=res,
    )
