"""Validation of an identified model: held-out prediction errors and ISO 9283 accuracy.

Prediction error on held-out poses ``k`` (not used in the fit): ``e_k = p_measured,k -
p_predicted,k`` (m, in the dataset's frame). Reported in mm: RMS of the 3-D norm
``sqrt(mean |e_k|^2)``, mean and max of ``|e_k|``, and per axis the RMS, mean and max ``|e|``.

ISO 9283:1998 (Manipulating industrial robots - performance criteria), section 7.2: for a
commanded position ``c`` attained ``n`` times at ``x_j``, with barycentre ``x_bar``:

* position accuracy ``AP = |x_bar - c|`` with components ``AP_x, AP_y, AP_z``;
* position repeatability ``RP = l_bar + 3 S_l``, ``l_j = |x_j - x_bar|``,
  ``S_l = sqrt(sum (l_j - l_bar)^2 / (n - 1))`` (only for ``n >= 2``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from calib.errors import InvalidInputError
from calib.kinematics import KinematicModel
from calib.units import MM_PER_M

__all__ = [
    "ISO9283Result",
    "PredictionErrors",
    "held_out_errors",
    "iso9283_accuracy",
    "prediction_errors",
]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class PredictionErrors:
    """Prediction error statistics (see module docstring); lengths in mm except ``errors_m``.

    Attributes:
        n: number of poses.
        rms_mm: RMS of the 3-D error norm.
        mean_mm: mean of the 3-D error norm.
        max_mm: maximum 3-D error norm.
        per_axis_rms_mm: ``(3,)`` RMS of x, y, z errors.
        per_axis_mean_mm: ``(3,)`` mean (signed) x, y, z errors.
        per_axis_max_mm: ``(3,)`` maximum absolute x, y, z errors.
        errors_m: ``(N, 3)`` measured minus predicted, m.
    """

    n: int
    rms_mm: float
    mean_mm: float
    max_mm: float
    per_axis_rms_mm: Array
    per_axis_mean_mm: Array
    per_axis_max_mm: Array
    errors_m: Array

    def summary(self, label: str = "held-out") -> str:
        """One aligned line of text."""
        ax = ", ".join(
            f"{c} {r:.4f}/{m:+.4f}/{x:.4f}"
            for c, r, m, x in zip(
                "xyz",
                self.per_axis_rms_mm,
                self.per_axis_mean_mm,
                self.per_axis_max_mm,
                strict=True,
            )
        )
        return (
            f"{label} ({self.n} poses): RMS {self.rms_mm:.4f} mm, mean {self.mean_mm:.4f} mm, "
            f"max {self.max_mm:.4f} mm; per axis RMS/mean/max mm: {ax}"
        )


def prediction_errors(predicted: ArrayLike, measured: ArrayLike) -> PredictionErrors:
    """Statistics of ``measured - predicted`` (both ``(N, 3)`` m, same frame).

    Raises:
        ValueError: shapes differ, empty, NaN.
    """
    p = np.asarray(predicted, dtype=np.float64)
    m = np.asarray(measured, dtype=np.float64)
    if p.shape != m.shape or p.ndim != 2 or p.shape[1] != 3 or p.shape[0] < 1:
        raise InvalidInputError(
            f"predicted and measured must both be (N, 3) m with N >= 1, got {p.shape} and {m.shape}"
        )
    if not (np.all(np.isfinite(p)) and np.all(np.isfinite(m))):
        raise InvalidInputError("predicted or measured contains NaN/inf; drop missing poses first")
    e = m - p
    norm = np.linalg.norm(e, axis=1)
    e.setflags(write=False)
    return PredictionErrors(
        n=int(e.shape[0]),
        rms_mm=float(np.sqrt(np.mean(norm**2)) * MM_PER_M),
        mean_mm=float(np.mean(norm) * MM_PER_M),
        max_mm=float(np.max(norm) * MM_PER_M),
        per_axis_rms_mm=np.sqrt(np.mean(e**2, axis=0)) * MM_PER_M,
        per_axis_mean_mm=np.mean(e, axis=0) * MM_PER_M,
        per_axis_max_mm=np.max(np.abs(e), axis=0) * MM_PER_M,
        errors_m=e,
    )


def held_out_errors(
    model: KinematicModel | object,
    q: ArrayLike,
    measured: ArrayLike,
    target_offset: ArrayLike | None = None,
) -> PredictionErrors:
    """Prediction errors of a model (or an :class:`~calib.identification.Identification`).

    Args:
        model: a :class:`KinematicModel` (then ``target_offset`` is required) or any object
            with ``predict(q)`` (an identification result).
        q: ``(N, n)`` held-out joint angles, rad.
        measured: ``(N, 3)`` measured target positions, m, in the model's reference frame.
        target_offset: flange point (m) for a bare model.
    """
    if isinstance(model, KinematicModel):
        if target_offset is None:
            raise InvalidInputError("target_offset (m, flange frame) is required with a bare model")
        pred = model.point(q, target_offset)
    elif hasattr(model, "predict"):
        pred = model.predict(q)  # type: ignore[attr-defined]
    else:
        raise InvalidInputError(f"model must be a KinematicModel or have predict(q), got {model!r}")
    return prediction_errors(pred, measured)


@dataclass(frozen=True)
class ISO9283Result:
    """ISO 9283 position accuracy and repeatability per commanded target (mm).

    Attributes:
        ap_mm: ``(M,)`` position accuracy ``AP`` per target.
        ap_xyz_mm: ``(M, 3)`` components ``AP_x, AP_y, AP_z`` (signed).
        rp_mm: ``(M,)`` repeatability ``RP`` (NaN with a single cycle).
        barycentre_m: ``(M, 3)`` barycentres, m.
        n_cycles: attained positions per target.
    """

    ap_mm: Array
    ap_xyz_mm: Array
    rp_mm: Array
    barycentre_m: Array
    n_cycles: int

    @property
    def ap_max_mm(self) -> float:
        """Largest AP over the targets, mm."""
        return float(np.max(self.ap_mm))

    @property
    def ap_mean_mm(self) -> float:
        """Mean AP over the targets, mm."""
        return float(np.mean(self.ap_mm))

    def summary(self) -> str:
        """Text: AP mean/max, RP max."""
        rp = f", RP max {np.nanmax(self.rp_mm):.4f} mm" if self.n_cycles > 1 else ""
        return (
            f"ISO 9283 over {self.ap_mm.size} targets x {self.n_cycles} cycles: AP mean "
            f"{self.ap_mean_mm:.4f} mm, AP max {self.ap_max_mm:.4f} mm{rp}"
        )


def iso9283_accuracy(commanded: ArrayLike, attained: ArrayLike) -> ISO9283Result:
    """ISO 9283 AP and RP (module docstring).

    Args:
        commanded: ``(M, 3)`` commanded positions, m.
        attained: ``(M, 3)`` (one cycle) or ``(M, n, 3)`` attained positions, m, same frame.

    Raises:
        ValueError: shape mismatch, NaN.
    """
    c = np.asarray(commanded, dtype=np.float64)
    a = np.asarray(attained, dtype=np.float64)
    if a.ndim == 2:
        a = a[:, None, :]
    if c.ndim != 2 or c.shape[1] != 3 or a.ndim != 3 or a.shape[0] != c.shape[0] or a.shape[2] != 3:
        raise InvalidInputError(
            f"commanded must be (M, 3) and attained (M, 3) or (M, n, 3) m, got {c.shape} and "
            f"{np.shape(attained)}"
        )
    if not (np.all(np.isfinite(c)) and np.all(np.isfinite(a))):
        raise InvalidInputError("commanded or attained contains NaN/inf")
    bary = a.mean(axis=1)
    ap_xyz = bary - c
    ap = np.linalg.norm(ap_xyz, axis=1)
    n = a.shape[1]
    if n > 1:
        lj = np.linalg.norm(a - bary[:, None, :], axis=2)
        rp = lj.mean(axis=1) + 3.0 * lj.std(axis=1, ddof=1)
    else:
        rp = np.full(c.shape[0], np.nan)
    return ISO9283Result(
        ap_mm=ap * MM_PER_M,
        ap_xyz_mm=ap_xyz * MM_PER_M,
        rp_mm=rp * MM_PER_M,
        barycentre_m=bary,
        n_cycles=n,
    )
