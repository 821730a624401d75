"""Result types of :func:`calib.registration.register` and :func:`register_batch`.

Frames follow ARCHITECTURE.md: a registration from a ``source`` frame ``s`` to a ``target``
frame ``t`` is ``T_t_s``: ``p_t = R p_s + t``. Lengths in the input's units (metres by convention).

Covariance convention (``covariance``, 6x6): the error state is ``(omega, delta_t)`` with the
true transform ``R = exp([omega]x) R_hat`` (a left, target-frame rotation perturbation, rad) and
``t = t_hat + delta_t`` (m). To first order the target registration error (TRE) of a source-frame
point ``p`` is ``delta_y = -[R_hat p]x omega + delta_t``, so
``cov(y) = J C J^T`` with ``J = [-[R_hat p]x, I]`` (Fitzpatrick, West & Maurer 1998 give the
isotropic special case).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from calib import transforms as tf
from calib.errors import InvalidInputError
from calib.units import to_arcsec, to_deg

__all__ = ["BatchRegistration", "Registration"]

Array = NDArray[np.float64]


def _tre_cov(rotation: Array, translation: Array, cov: Array, points: ArrayLike) -> Array:
    del translation
    p = np.asarray(points, dtype=np.float64)
    if p.shape[-1:] != (3,) or p.ndim > 2 or not np.all(np.isfinite(p)):
        raise InvalidInputError(
            f"points: expected finite (3,) or (M, 3) source-frame points, got shape {p.shape}"
        )
    rp = p @ rotation.T
    j = np.concatenate([-tf.skew(rp), np.broadcast_to(np.eye(3), rp.shape + (3,))], axis=-1)
    return j @ cov @ np.swapaxes(j, -1, -2)


@dataclass(frozen=True)
class Registration:
    """A rigid transform from the source frame to the target frame, with its diagnostics.

    Attributes:
        transform: ``(4, 4)`` ``T_target_source``.
        rotation: ``(3, 3)`` proper rotation (det = +1).
        translation: ``(3,)`` in the input's length unit.
        residuals: ``(N, 3)`` target minus transformed source.
        rms: root mean square of the residual norms, ``sqrt(mean |r_i|^2)``.
        method: the method name (one of ``METHODS``).
        singular_values: ``(3,)`` singular values of the centred cross-covariance ``H = A^T B``
            (squared length units).
        condition: ``(s1+s2)/(s2+s3)``, condition number of the isotropic rotation normal
            matrix; large means the rotation about one axis is weakly determined.
        reflection: True when the unconstrained least-squares optimum is a significant reflection
            (mirrored data: a handedness or correspondence error). The rotation returned is still
            proper, but it cannot fit such data.
        covariance: ``(6, 6)`` covariance of (rotation vector rad, translation) or None.
        chi2: the goodness-of-fit statistic ``sum r_i^T (S_b + R S_a R^T)^-1 r_i`` (``ml``).
        dof: degrees of freedom of ``chi2``: ``3N - 6``.
        details: method-specific extras (e.g. ``steps`` of ``characteristic_line``; ``costs``
            and ``converged`` of ``ml``) and the checks' figures (``scale_ratio``, with
            covariances ``residual_ratio``).
        warnings: human-readable warnings (mirrored data; target and source clouds of
            different size, with the likely unit pair; residuals beyond what the covariance or
            the model-error allowance explain; ``ml`` not converged), also printed by
            :meth:`summary`.
    """

    transform: Array
    rotation: Array
    translation: Array
    residuals: Array
    rms: float
    method: str
    singular_values: Array
    condition: float
    reflection: bool
    covariance: Array | None = None
    chi2: float | None = None
    dof: int = 0
    details: Mapping[str, Any] = field(default_factory=dict)
    warnings: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "details", MappingProxyType(dict(self.details)))

    @property
    def sse(self) -> float:
        """Residual sum of squares ``sum |r_i|^2`` (squared length unit)."""
        return float(np.sum(self.residuals**2))

    @property
    def point_errors(self) -> Array:
        """``(N,)`` residual norms ``|r_i|`` (length unit)."""
        return np.linalg.norm(self.residuals, axis=-1)

    def summary(self, *, length_scale: float = 1e3, unit: str = "mm") -> str:
        """A human-readable report: errors in ``unit`` (input metres times ``length_scale``), deg.

        Args:
            length_scale: factor from the input's length unit to ``unit`` (1e3: m -> mm).
            unit: label of the printed length unit.
        """
        err = self.point_errors * length_scale
        angle = float(to_deg(tf.rotation_angle(self.rotation)))
        t = self.translation * length_scale
        lines = [
            f"registration ({self.method}), {err.size} points",
            f"  rotation angle {angle:.6f} deg, translation ({t[0]:.4f}, {t[1]:.4f}, "
            f"{t[2]:.4f}) {unit}",
            f"  residual RMS {self.rms * length_scale:.4f} {unit}, max {err.max():.4f} {unit}",
            "  cross-covariance singular values "
            + ", ".join(f"{v:.3g}" for v in self.singular_values)
            + f" (input units^2), rotation conditioning {self.condition:.3g}",
        ]
        if self.chi2 is not None:
            lines.append(f"  chi2 {self.chi2:.3f} with {self.dof} dof")
        if self.covariance is not None:
            sd = np.sqrt(np.diag(self.covariance))
            lines.append(
                "  1-sigma rotation ("
                + ", ".join(f"{to_arcsec(v):.3g}" for v in sd[:3])
                + ") arcsec, translation ("
                + ", ".join(f"{v * length_scale:.3g}" for v in sd[3:])
                + f") {unit}"
            )
        lines.extend(f"  WARNING: {w}" for w in self.warnings)
        return "\n".join(lines)

    def apply(self, points: ArrayLike) -> Array:
        """Map ``(3,)`` or ``(N, 3)`` source-frame points into the target frame: ``R p + t``."""
        p = np.asarray(points, dtype=np.float64)
        if p.shape[-1:] != (3,) or p.ndim > 2:
            raise InvalidInputError(f"points: expected (3,) or (N, 3), got shape {p.shape}")
        return p @ self.rotation.T + self.translation

    def inverse(self) -> Registration:
        """The registration from target to source: ``T^-1 = [R^T, -R^T t]``.

        Residuals become ``source - T^-1 target = -R^T r``; the covariance is propagated with
        ``omega' = -R^T omega`` and ``delta_t' = -R^T [t]x omega - R^T delta_t``.
        """
        rt = self.rotation.T
        t_inv = -rt @ self.translation
        cov = None
        if self.covariance is not None:
            j = np.zeros((6, 6))
            j[:3, :3] = -rt
            j[3:, :3] = -rt @ tf.skew(self.translation)
            j[3:, 3:] = -rt
            cov = j @ self.covariance @ j.T
        s = self.singular_values
        return Registration(
            transform=tf.homogeneous(rt, t_inv),
            rotation=rt,
            translation=t_inv,
            residuals=-self.residuals @ rt.T,
            rms=self.rms,
            method=self.method,
            singular_values=s,
            condition=self.condition,
            reflection=self.reflection,
            covariance=cov,
            chi2=self.chi2,
            dof=self.dof,
            details={"inverse_of": self.method, **dict(self.details)},
            warnings=self.warnings,
        )

    def tre_covariance(self, points: ArrayLike) -> Array:
        """First-order covariance of the mapped position of source-frame ``points``.

        ``cov(R p + t) = J C J^T`` with ``J = [-[R p]x, I]`` (see the module docstring). The
        uncertainty of ``p`` itself is not included: this is the target registration error of
        the transform. It grows with the lever arm from the fiducials' centroid, so points of the
        robot's working volume outside the fiducials' hull get larger errors.

        Args:
            points: ``(3,)`` or ``(M, 3)`` source-frame points (m).

        Returns:
            ``(3, 3)`` or ``(M, 3, 3)`` covariances in the target frame (m^2).

        Raises:
            ValueError: if this registration has no covariance (only ``ml`` provides one).
        """
        if self.covariance is None:
            raise InvalidInputError(
                f"tre_covariance: method {self.method!r} gives no covariance; register with "
                "method='ml' (and source_cov/target_cov) to predict the registration error"
            )
        return _tre_cov(self.rotation, self.translation, self.covariance, points)


@dataclass(frozen=True)
class BatchRegistration:
    """Vectorised results of :func:`register_batch`: arrays with a leading trial axis ``B``.

    Attributes mirror :class:`Registration`: ``transforms (B,4,4)``, ``rotations (B,3,3)``,
    ``translations (B,3)``, ``residuals (B,N,3)``, ``rms (B,)``, ``singular_values (B,3)``,
    ``condition (B,)``, ``reflection (B,)``, ``covariance (B,6,6)`` or None, ``chi2 (B,)`` or None.
    ``converged (B,)`` is all True for closed-form methods. Index it to get a :class:`Registration`.
    """

    transforms: Array
    rotations: Array
    translations: Array
    residuals: Array
    rms: Array
    method: str
    singular_values: Array
    condition: Array
    reflection: Array
    covariance: Array | None = None
    chi2: Array | None = None
    dof: int = 0
    converged: Array | None = None
    warnings: tuple[str, ...] = ()

    def __len__(self) -> int:
        return int(self.rotations.shape[0])

    def __getitem__(self, i: int) -> Registration:
        return Registration(
            transform=self.transforms[i],
            rotation=self.rotations[i],
            translation=self.translations[i],
            residuals=self.residuals[i],
            rms=float(self.rms[i]),
            method=self.method,
            singular_values=self.singular_values[i],
            condition=float(self.condition[i]),
            reflection=bool(self.reflection[i]),
            covariance=None if self.covariance is None else self.covariance[i],
            chi2=None if self.chi2 is None else float(self.chi2[i]),
            dof=self.dof,
        )

    def tre_covariance(self, points: ArrayLike) -> Array:
        """Per-trial TRE covariance ``(B, 3, 3)`` or ``(B, M, 3, 3)`` of source ``points``."""
        if self.covariance is None:
            raise InvalidInputError(
                f"tre_covariance: method {self.method!r} gives no covariance; use method='ml'"
            )
        p = np.asarray(points, dtype=np.float64)
        single = p.ndim == 1
        p2 = np.atleast_2d(p)
        rp = np.einsum("bij,mj->bmi", self.rotations, p2)
        eye = np.broadcast_to(np.eye(3), rp.shape + (3,))
        j = np.concatenate([-tf.skew(rp), eye], axis=-1)
        out = j @ self.covariance[:, None] @ np.swapaxes(j, -1, -2)
        return out[:, 0] if single else out
