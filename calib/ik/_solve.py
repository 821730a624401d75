"""``solve`` and ``IKResult``, the inputs' checks; the method is described in :mod:`calib.ik`."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from calib.errors import InvalidInputError
from calib.ik._configuration import (
    _config_ok,
    _fill_reference,
    _indicators,
    _signs,
)
from calib.ik._lm import _lm
from calib.ik._reach import outside_reach
from calib.ik._retries import _Attempts, _retry_unsolved, _solve_chained, _Targets
from calib.ik.errors import (
    _raise_flipped,
    _raise_unreachable,
)
from calib.kinematics import JointLimitError, KinematicModel
from calib.units import UDEG_PER_DEG, UM_PER_M, to_deg

__all__ = ["IKResult", "solve"]

Array = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class IKResult:
    """Result of :func:`solve`; per-target arrays lose their leading axis for one ``(3,)`` target.

    Attributes:
        q: ``(N, n)`` (or ``(n,)``) joint angles, rad.
        position_error_m: ``(N,)`` distance from the target of the flange point, m.
        rotation_error_rad: ``(N,)`` angle of ``R_target R(q)^T``, rad (0 without orientations).
        iterations: ``(N,)`` LM iterations spent on each target (all attempts).
        converged: ``(N,)`` both errors at or below ``tol``.
        configuration: ``(N, 3)`` signs (+1, -1, 0 = singular) of shoulder, elbow, wrist.
        reference_configuration: ``(3,)`` signs the solutions were held to.
        configuration_ok: ``(N,)`` no determined indicator differs from the reference.
    """

    q: Array
    position_error_m: Array
    rotation_error_rad: Array
    iterations: NDArray[np.int64]
    converged: NDArray[np.bool_]
    configuration: NDArray[np.int64]
    reference_configuration: NDArray[np.int64]
    configuration_ok: NDArray[np.bool_]

    @property
    def max_position_error_m(self) -> float:
        """Largest position error, m."""
        return float(np.max(self.position_error_m))

    def summary(self) -> str:
        """One line for reports: targets, convergence, worst errors in um and udeg."""
        n = int(np.size(self.converged))
        return (
            f"IK: {int(np.sum(self.converged))}/{n} converged, "
            f"max position error {np.max(self.position_error_m) * UM_PER_M:.3g} um, "
            f"max rotation error "
            f"{to_deg(np.max(self.rotation_error_rad)) * UDEG_PER_DEG:.3g} udeg, "
            f"median iterations {np.median(self.iterations):.0f}"
        )


def _as_points(value: ArrayLike, name: str) -> tuple[Array, bool]:
    arr = np.asarray(value, dtype=np.float64)
    single = arr.ndim == 1
    arr2 = arr[None] if single else arr
    if arr2.ndim != 2 or arr2.shape[1] != 3 or arr2.shape[0] < 1:
        raise InvalidInputError(f"{name} must have shape (3,) or (N, 3) in metres, got {arr.shape}")
    if not np.all(np.isfinite(arr2)):
        bad = int(np.argwhere(~np.isfinite(arr2))[0, 0])
        raise InvalidInputError(f"{name} contains NaN or inf (row {bad}); give finite metres")
    return arr2, single


def _as_rotations(value: ArrayLike, n_targets: int) -> Array:
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape == (3, 3):
        arr = np.broadcast_to(arr, (n_targets, 3, 3))
    if arr.shape != (n_targets, 3, 3):
        raise InvalidInputError(
            f"orientations must have shape (3, 3) or ({n_targets}, 3, 3) (one flange rotation "
            f"per target), got {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        raise InvalidInputError("orientations contains NaN or inf; give finite rotation matrices")
    ortho = np.abs(np.einsum("nki,nkj->nij", arr, arr) - np.eye(3)).max(axis=(1, 2))
    det = np.linalg.det(arr)
    bad = (ortho > 1e-6) | (det < 0)
    if np.any(bad):
        k = int(np.flatnonzero(bad)[0])
        raise InvalidInputError(
            f"orientations[{k}] is not a proper rotation (|R^T R - I| = {ortho[k]:.2e}, "
            f"det = {det[k]:.4f}); give an orthonormal matrix with det +1"
        )
    # Polar projection (nearest rotation, Higham 1986) removes round-off below 1e-6.
    u, _, vt = np.linalg.svd(arr)
    return u @ vt


def _as_flange_point(value: ArrayLike) -> Array:
    pf = np.asarray(value, dtype=np.float64)
    if pf.shape != (3,) or not np.all(np.isfinite(pf)):
        raise InvalidInputError(
            f"p_flange must be one finite point (3,) in the flange frame, metres; got shape "
            f"{pf.shape}" + ("" if pf.shape != (3,) else " with NaN/inf")
        )
    return pf


def _check_options(tol: float, max_iter: int, on_flip: str, config_threshold: float) -> None:
    if not (np.isfinite(tol) and tol > 0):
        raise InvalidInputError(f"tol must be a positive number (m and rad), got {tol}")
    if int(max_iter) != max_iter or max_iter < 1:
        raise InvalidInputError(f"max_iter must be a positive integer, got {max_iter}")
    if on_flip not in ("raise", "report"):
        raise InvalidInputError(f"on_flip must be 'raise' or 'report', got {on_flip!r}")
    if not (0 < config_threshold < 1):
        raise InvalidInputError(f"config_threshold must lie in (0, 1), got {config_threshold}")


def _as_seeds(
    model: KinematicModel, seed: ArrayLike | None, n_t: int, enforce_limits: bool
) -> Array:
    """``(n_t, n)`` starting joint angles: ``seed`` broadcast, or the joint limits' midpoints."""
    n = model.n_joints
    if seed is None:
        return np.broadcast_to(model.joint_limits.mean(axis=1), (n_t, n)).copy()
    s = np.asarray(seed, dtype=np.float64)
    if s.shape not in ((n,), (n_t, n)):
        raise InvalidInputError(
            f"seed must have shape ({n},) or ({n_t}, {n}) joint angles in rad, got {s.shape}"
        )
    if not np.all(np.isfinite(s)):
        raise InvalidInputError("seed contains NaN or inf; give finite joint angles in rad")
    try:
        model.check_q(s, enforce_limits=enforce_limits)
    except JointLimitError as exc:
        raise JointLimitError(
            f"seed is outside the joint limits: {exc}; give a seed inside model.joint_limits "
            "or pass enforce_limits=False"
        ) from exc
    return np.broadcast_to(s, (n_t, n)).copy()


def _first_configuration(
    model: KinematicModel, seeds: Array, q: Array, conv: Array, threshold: float
) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """The reference signs (the seed's, completed by the solved targets) and the first raw signs.

    Internally the raw signs are compared (a near-singular solution on the wrong side is
    retried too); only determined indicators count as flips in the result. All zero unless a
    6-joint arm.
    """
    if model.n_joints != 6:
        return np.zeros(3, dtype=np.int64), np.zeros((q.shape[0], 3), dtype=np.int64)
    ref = _signs(_indicators(model.frames(seeds[:1])), threshold)[0]
    ind0 = _indicators(model.frames(q))
    cfg = np.sign(ind0).astype(np.int64)
    return _fill_reference(ref, _signs(ind0, threshold), conv), cfg


def solve(
    model: KinematicModel,
    positions: ArrayLike,
    p_flange: ArrayLike,
    *,
    orientations: ArrayLike | None = None,
    seed: ArrayLike | None = None,
    enforce_limits: bool = True,
    tol: float = 1e-9,
    max_iter: int = 200,
    keep_configuration: bool = True,
    on_flip: str = "raise",
    raise_unreachable: bool = True,
    chain: bool = False,
    config_threshold: float = 1e-3,
) -> IKResult:
    """Joint angles that put ``p_flange`` on each target (and the flange in each orientation).

    Args:
        model: any kinematic model; targets are in its reference frame.
        positions: ``(3,)`` or ``(N, 3)`` target positions, m.
        p_flange: ``(3,)`` point in the flange frame to place on the targets, m.
        orientations: ``None`` (position only) or ``(3, 3)`` / ``(N, 3, 3)`` flange rotations
            ``R_ref_flange`` to reach.
        seed: ``(n,)`` or ``(N, n)`` starting joint angles, rad; default the midpoint of the
            joint limits. Its arm configuration is the one held (module docstring).
        enforce_limits: keep every iterate inside ``model.joint_limits``; the seed must then be
            inside them too.
        tol: convergence tolerance, m for the position and rad for the rotation error.
        max_iter: LM iterations per attempt.
        keep_configuration: retry (chained and continuation seeds) a solution that flips the
            shoulder, elbow or wrist relative to the reference configuration (6-joint models).
        on_flip: what to do with a solution still flipped after the retries: ``"raise"``
            (:class:`ConfigurationFlipError`) or ``"report"`` (``configuration_ok`` False).
        raise_unreachable: raise :class:`UnreachableTargetError` for targets that do not
            converge; otherwise return them with ``converged`` False.
        chain: solve the targets strictly in order, each seeded from the previous solution.
        config_threshold: indicator magnitude below which a configuration is singular.

    Returns:
        :class:`IKResult`.

    Raises:
        ValueError: malformed arguments (the message names the argument).
        UnreachableTargetError: a target out of reach (index, position in mm, distance in mm).
        ConfigurationFlipError: ``on_flip="raise"`` and a target is only reached flipped.
    """
    if not isinstance(model, KinematicModel):
        raise InvalidInputError(
            f"model must be a calib.kinematics.KinematicModel, got {type(model)}"
        )
    pos, single = _as_points(positions, "positions")
    n_t, n = pos.shape[0], model.n_joints
    pf = _as_flange_point(p_flange)
    rot = None if orientations is None else _as_rotations(orientations, n_t)
    _check_options(tol, max_iter, on_flip, config_threshold)
    limits = model.joint_limits if enforce_limits else None
    seeds = _as_seeds(model, seed, n_t, enforce_limits)
    check_cfg = keep_configuration and n == 6

    if chain:
        q, perr, rerr, iters = _solve_chained(model, seeds[0], pf, pos, rot, limits, tol, max_iter)
    else:
        q, perr, rerr, iters = _lm(
            model, seeds, pf, pos, rot, limits=limits, tol=tol, max_iter=max_iter
        )
    conv = (perr <= tol) & (rerr <= tol)
    ref, cfg = _first_configuration(model, seeds, q, conv, config_threshold)
    best = _Attempts(
        q=q,
        position_error_m=perr,
        rotation_error_rad=rerr,
        iterations=iters,
        converged=conv,
        configuration=cfg,
        reference_configuration=ref,
        configuration_ok=_config_ok(cfg, ref),
        tol=tol,
        check_configuration=check_cfg,
    )

    # Targets the link lengths already prove out of reach are not retried (the retries cost
    # most of the time on random targets, and cannot succeed there). The margin is the largest
    # wrist-centre displacement a solution within tol could hide. Needed only if one failed.
    gap = outside_reach(model, pos, pf, rot, tol) if np.any(best.unsolved()) else np.zeros(n_t)
    if not chain:
        targets = _Targets(model, pf, pos, rot, limits, max_iter)
        _retry_unsolved(best, targets, seeds, ~(gap > 1e-9))
    q, iters, conv = best.q, best.iterations, best.converged
    perr, rerr = best.position_error_m, best.rotation_error_rad
    if raise_unreachable and not np.all(conv):
        _raise_unreachable(pos, perr, rerr, conv, rot is not None, tol, iters, gap)
    cfg, ok_cfg = best.configuration, best.configuration_ok
    if n == 6:
        cfg = _signs(_indicators(model.frames(q)), config_threshold)
        ok_cfg = _config_ok(cfg, ref)
    flipped = conv & ~ok_cfg
    if check_cfg and on_flip == "raise" and np.any(flipped):
        _raise_flipped(pos, cfg, ref, flipped)

    def _out(a: np.ndarray) -> np.ndarray:
        return a[0] if single else a

    return IKResult(
        q=_out(q),
        position_error_m=_out(perr),
        rotation_error_rad=_out(rerr),
        iterations=_out(iters),
        converged=_out(conv),
        configuration=_out(cfg),
        reference_configuration=ref,
        configuration_ok=_out(ok_cfg),
    )
