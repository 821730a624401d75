"""The solvers of :func:`calib.identification.identify`: the measurement problem, LM, pinv-GN.

``_Problem`` holds joint angles, measurements (m) and the GLS whitening ``L^-1``; ``lm`` is
Levenberg-Marquardt (Marquardt 1963, with Moré's diagonal scaling) with an optional Huber loss
by iterative reweighting; ``gauss_newton_pinv`` is the paper's generalised-inverse Gauss-Newton
(Liu et al. 2016, eqs. (17)-(20)). Internal to :mod:`calib.identification`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from calib.identifiability import full_jacobian
from calib.identification.options import IdentificationError
from calib.kinematics import KinematicModel

Array = NDArray[np.float64]


@dataclass
class _Problem:
    q: Array
    y: Array
    winv: Array | None  # (N, 3, 3) whitening L^-1
    idx: NDArray[np.intp]
    n: int

    def residual(self, model: KinematicModel, offset: Array) -> Array:
        r = self.y - model.point(self.q, offset)
        if self.winv is not None:
            r = np.einsum("nij,nj->ni", self.winv, r)
        return r

    def jacobian(self, model: KinematicModel, offset: Array) -> Array:
        j = full_jacobian(model, self.q, offset)[:, :, self.idx]
        if self.winv is not None:
            j = np.einsum("nij,njk->nik", self.winv, j)
        return j

    def apply(
        self, model: KinematicModel, offset: Array, dx: Array
    ) -> tuple[KinematicModel, Array]:
        full = np.zeros(5 * self.n + 9)
        full[self.idx] = dx
        return model.perturbed(full[: 5 * self.n + 6]), offset + full[5 * self.n + 6 :]


def _huber(e: Array, c: float | None) -> tuple[float, Array]:
    """Robust cost ``sum rho(e_k)`` and IRLS weights for per-pose residual norms ``e``."""
    if c is None:
        return 0.5 * float(np.sum(e**2)), np.ones_like(e)
    small = e <= c
    rho = np.where(small, 0.5 * e**2, c * e - 0.5 * c**2)
    w = np.where(small, 1.0, c / np.maximum(e, 1e-300))
    return float(np.sum(rho)), w


@dataclass
class _SolveResult:
    model: KinematicModel
    offset: Array
    converged: bool
    reason: str
    iterations: int
    history: list[float]
    weights: Array


def _lm(
    prob: _Problem,
    model: KinematicModel,
    offset: Array,
    *,
    huber: float | None,
    max_iter: int,
    ftol: float,
    xtol: float,
    gtol: float,
) -> _SolveResult:
    r = prob.residual(model, offset)
    cost, w = _huber(np.linalg.norm(r, axis=1), huber)
    history = [cost]
    lam = 1e-3
    it = 0

    def _stop(converged: bool, reason: str) -> _SolveResult:
        # the solver's state as it stands at the call (closure reads the current bindings)
        return _SolveResult(model, offset, converged, reason, it, history, w)

    while it < max_iter:
        j = prob.jacobian(model, offset)
        sw = np.sqrt(w)[:, None]
        jw = (j * sw[..., None]).reshape(-1, j.shape[2])
        rw = (r * sw).reshape(-1)
        a = jw.T @ jw
        g = jw.T @ rw
        d = np.sqrt(np.maximum(np.diag(a), 1e-300))
        if not np.all(np.isfinite(a)) or not np.all(np.isfinite(g)):
            return _stop(False, "non-finite Jacobian")
        gnorm = float(np.max(np.abs(g / d)))
        if cost <= 1e-30 or gnorm <= gtol * max(np.sqrt(2 * cost), 1e-300):
            reason = (
                "the residual is zero to machine precision"
                if cost <= 1e-30
                else f"scaled gradient {gnorm:.3g} <= gtol {gtol:g} * |r|"
            )
            return _stop(True, reason)
        while True:
            try:
                dx = np.linalg.solve(a + lam * np.diag(np.diag(a)), g)
            except np.linalg.LinAlgError:
                dx = np.full_like(g, np.nan)
            if np.all(np.isfinite(dx)):
                m_new, o_new = prob.apply(model, offset, dx)
                r_new = prob.residual(m_new, o_new)
                cost_new, w_new = _huber(np.linalg.norm(r_new, axis=1), huber)
            else:
                cost_new = np.inf
            if np.isfinite(cost_new) and cost_new <= cost:
                break
            lam *= 10.0
            if lam > 1e12:
                # No descent step exists: either a minimum (gradient tiny) or a failure.
                pred = float(g @ np.linalg.lstsq(a, g, rcond=None)[0]) / 2
                if pred <= max(ftol, 1e-12) * cost * 10:
                    return _stop(
                        True, "no step reduces the cost further (at a minimum to rounding)"
                    )
                return _stop(
                    False,
                    f"Levenberg-Marquardt stalled: damping reached 1e12 with the predicted "
                    f"reduction {pred:.3g} still > ftol * cost",
                )
        it += 1
        lam = max(lam / 10.0, 1e-12)
        step = float(np.linalg.norm(d * dx))
        drop = cost - cost_new
        model, offset, r, w, cost = m_new, o_new, r_new, w_new, cost_new
        history.append(cost)
        if drop <= ftol * max(cost + drop, 1e-300):
            return _stop(
                True,
                f"relative cost reduction {drop / max(cost + drop, 1e-300):.3g} <= ftol {ftol:g}",
            )
        if step <= xtol * (1.0 + np.sqrt(2 * cost)):
            return _stop(True, f"step {step:.3g} (scaled) <= xtol {xtol:g}")
    return _stop(
        False,
        f"maximum of {max_iter} iterations reached (last relative cost reduction "
        f"{(history[-2] - history[-1]) / max(history[-2], 1e-300):.3g})"
        if len(history) > 1
        else f"maximum of {max_iter} iterations reached",
    )


def _gauss_newton_pinv(
    prob: _Problem,
    model: KinematicModel,
    offset: Array,
    *,
    max_iter: int,
    xtol: float,
    rcond: float,
) -> _SolveResult:
    r = prob.residual(model, offset)
    cost = 0.5 * float(np.sum(r**2))
    history = [cost]
    w = np.ones(r.shape[0])
    it = 0

    def _stop(converged: bool, reason: str) -> _SolveResult:
        # the solver's state as it stands at the call (closure reads the current bindings)
        return _SolveResult(model, offset, converged, reason, it, history, w)

    while it < max_iter:
        it += 1
        j = prob.jacobian(model, offset).reshape(-1, prob.idx.size)
        dx = np.linalg.pinv(j, rcond=rcond) @ r.reshape(-1)
        if not np.all(np.isfinite(dx)):
            return _stop(False, "non-finite step")
        model, offset = prob.apply(model, offset, dx)
        r = prob.residual(model, offset)
        cost = 0.5 * float(np.sum(r**2))
        history.append(cost)
        if not np.isfinite(cost):
            return _stop(False, "the cost became non-finite")
        moved = float(np.sqrt(np.mean(np.sum((j @ dx).reshape(-1, 3) ** 2, axis=1))))
        if moved <= xtol:
            return _stop(
                True, f"predicted position change of the last step {moved * 1e9:.3g} nm RMS <= xtol"
            )
    return _stop(
        False,
        f"maximum of {max_iter} Gauss-Newton iterations reached; last cost change "
        f"{history[-2] - history[-1]:.3g}",
    )


def _whitening(cov: Array) -> Array:
    bad = []
    chol = np.empty_like(cov)
    for k in range(cov.shape[0]):
        try:
            chol[k] = np.linalg.cholesky(cov[k])
        except np.linalg.LinAlgError:
            bad.append(k)
    if bad:
        raise IdentificationError(
            f"cov of poses {bad[:10]} is not positive definite (eigenvalues "
            f"{np.linalg.eigvalsh(0.5 * (cov[bad[0]] + cov[bad[0]].T)).tolist()} m^2); give "
            "symmetric positive-definite 3x3 covariances or drop them (use_covariance=False)"
        )
    eye = np.broadcast_to(np.eye(3), cov.shape)
    return np.linalg.solve(chol, eye)
