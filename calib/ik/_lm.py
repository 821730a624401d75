"""The inverse kinematics' core: batched, projected Levenberg-Marquardt from given seeds.

The residual, its Jacobian and the damped least-squares iteration with the joint limits
inside it are described in :mod:`calib.ik` ("Problem", "Method").
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from calib import transforms as tf
from calib.kinematics import KinematicModel, joint_jacobian_from_frames

__all__: list[str] = []

Array = NDArray[np.float64]


def _flange_points(flange: Array, p_flange: Array) -> Array:
    """``(N, 3)`` point ``p_flange`` (flange frame, m) carried by ``(N, 4, 4)`` flange poses."""
    return np.einsum("nij,j->ni", flange[:, :3, :3], p_flange) + flange[:, :3, 3]


def _residual(
    model: KinematicModel, q: Array, p_flange: Array, pos: Array, rot: Array | None
) -> tuple[Array, Array, Array, Array]:
    """Residual ``(N, m)``, Jacobian ``(N, m, n)``, position and rotation errors, frames."""
    frames = model.frames(q)
    flange = frames[:, -1] @ model.tool
    p = _flange_points(flange, p_flange)
    jp = joint_jacobian_from_frames(frames, p)
    ep = pos - p
    if rot is None:
        return ep, jp, np.linalg.norm(ep, axis=1), frames
    er = tf.matrix_to_rotvec(rot @ np.swapaxes(flange[:, :3, :3], 1, 2))
    e = np.concatenate([ep, er], axis=1)
    jac = np.concatenate([jp, frames[:, :-1, :3, 2].transpose(0, 2, 1)], axis=1)
    return e, jac, np.linalg.norm(ep, axis=1), frames


def _lm(
    model: KinematicModel,
    q0: Array,
    p_flange: Array,
    pos: Array,
    rot: Array | None,
    *,
    limits: Array | None,
    tol: float,
    max_iter: int,
) -> tuple[Array, Array, Array, NDArray[np.int64]]:
    """Batched projected LM from ``q0``; returns q, position err, rotation err, iterations."""
    n_t, n = q0.shape
    q = q0.copy()
    if limits is not None:
        q = np.clip(q, limits[:, 0], limits[:, 1])
    e, jac, perr, _ = _residual(model, q, p_flange, pos, rot)
    rerr = np.linalg.norm(e[:, 3:], axis=1) if rot is not None else np.zeros(n_t)
    cost = np.einsum("ni,ni->n", e, e)
    lam = np.full(n_t, 1e-3)
    iters = np.zeros(n_t, dtype=np.int64)
    active = ~((perr <= tol) & (rerr <= tol))
    eye = np.eye(n)
    for _ in range(max_iter):
        if not np.any(active):
            break
        idx = np.flatnonzero(active)
        ja, ea, qa = jac[idx], e[idx], q[idx]
        jtj = np.einsum("nki,nkj->nij", ja, ja)
        jte = np.einsum("nki,nk->ni", ja, ea)
        dq = np.linalg.solve(jtj + lam[idx, None, None] * eye, jte[..., None])[..., 0]
        if limits is not None:
            lo, hi = limits[:, 0], limits[:, 1]
            blocked = ((qa <= lo + 1e-14) & (dq < 0)) | ((qa >= hi - 1e-14) & (dq > 0))
            if np.any(blocked):
                rows = np.flatnonzero(blocked.any(axis=1))
                free = (~blocked[rows]).astype(np.float64)
                jb = ja[rows] * free[:, None, :]
                jtj_b = np.einsum("nki,nkj->nij", jb, jb)
                jte_b = np.einsum("nki,nk->ni", jb, ea[rows])
                dq[rows] = np.linalg.solve(
                    jtj_b + lam[idx[rows], None, None] * eye, jte_b[..., None]
                )[..., 0]
            q_try = np.clip(qa + dq, lo, hi)
        else:
            q_try = qa + dq
        rot_a = None if rot is None else rot[idx]
        e_t, j_t, p_t, _ = _residual(model, q_try, p_flange, pos[idx], rot_a)
        c_t = np.einsum("ni,ni->n", e_t, e_t)
        better = c_t < cost[idx]
        acc = idx[better]
        q[acc], e[acc], jac[acc], cost[acc] = q_try[better], e_t[better], j_t[better], c_t[better]
        perr[acc] = p_t[better]
        if rot is not None:
            rerr[acc] = np.linalg.norm(e_t[better, 3:], axis=1)
        lam[acc] = np.maximum(lam[acc] * 0.1, 1e-15)
        rej = idx[~better]
        lam[rej] *= 10.0
        iters[idx] += 1
        done = (perr <= tol) & (rerr <= tol)
        active &= ~done
        # Stalled: damping so large that the step is nil, or a step below round-off.
        stalled = (lam[idx] > 1e8) | (np.abs(dq).max(axis=1) < 1e-15)
        active[idx[stalled]] = False
    return q, perr, rerr, iters
