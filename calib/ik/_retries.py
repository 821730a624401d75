"""Where the inverse kinematics starts again: solved neighbours, continuation, a start grid.

The retries of :func:`calib.ik.solve` ("Seeding" in :mod:`calib.ik`), which keep the best
attempt per target (:class:`_Attempts`): seed chaining from the nearest solved target,
continuation from the seed along a straight line to the target, multi-start from the nodes of a
fixed regular grid of joint angles nearest the target; and the strict one-after-the-other chain
of ``chain=True``. No randomness: the same input gives the same output.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from calib import transforms as tf
from calib.ik._configuration import _config_ok, _indicators, _raw_configuration
from calib.ik._lm import _flange_points, _lm
from calib.kinematics import KinematicModel

__all__: list[str] = []

Array = NDArray[np.float64]


@dataclass(eq=False)
class _Attempts:
    """The best attempt so far per target (arrays updated in place by every retry).

    The fields of :class:`calib.ik.IKResult`, spelled the same, always ``(N, ...)``;
    ``configuration`` holds the raw signs (no singularity threshold), ``iterations`` count all
    attempts; ``tol`` the convergence tolerance; ``check_configuration`` whether a flip counts
    as unsolved.
    """

    q: Array
    position_error_m: Array
    rotation_error_rad: Array
    iterations: NDArray[np.int64]
    converged: NDArray[np.bool_]
    configuration: NDArray[np.int64]
    reference_configuration: NDArray[np.int64]
    configuration_ok: NDArray[np.bool_]
    tol: float
    check_configuration: bool

    def unsolved(self) -> NDArray[np.bool_]:
        """Targets not converged, or flipped when the configuration is kept."""
        return ~self.converged | (~self.configuration_ok if self.check_configuration else False)

    def merge(
        self, idx: NDArray[np.int64], qn: Array, pn: Array, rn: Array, itn: Array, cn: Array
    ) -> None:
        """Keep a new attempt where it ranks above the current one (see :func:`_accept`)."""
        self.iterations[idx] += itn
        tol = self.tol
        for m, k in enumerate(idx):
            if _accept(
                pn[m],
                rn[m],
                cn[m],
                self.position_error_m[k],
                self.rotation_error_rad[k],
                self.configuration_ok[k],
                self.reference_configuration,
                tol,
                self.check_configuration,
            ):
                self.q[k], self.configuration[k] = qn[m], cn[m]
                self.position_error_m[k], self.rotation_error_rad[k] = pn[m], rn[m]
                self.converged[k] = (pn[m] <= tol) & (rn[m] <= tol)
                ref = self.reference_configuration
                self.configuration_ok[k] = _config_ok(cn[m : m + 1], ref)[0]


def _accept(
    p: float,
    r: float,
    c: Array,
    p_old: float,
    r_old: float,
    ok_old: bool,
    ref: Array,
    tol: float,
    check_cfg: bool,
) -> bool:
    conv_new = p <= tol and r <= tol
    conv_old = p_old <= tol and r_old <= tol
    ok_new = bool(_config_ok(c[None], ref)[0]) or not check_cfg
    ok_old = ok_old or not check_cfg
    rank_new = (conv_new and ok_new, conv_new, -(p + r))
    rank_old = (conv_old and ok_old, conv_old, -(p_old + r_old))
    return rank_new > rank_old


@dataclass(frozen=True, eq=False)
class _Targets:
    """What every retry solves: the model, the flange point, the targets and the LM settings.

    ``pf`` ``(3,)`` flange frame, m; ``pos`` ``(N, 3)`` m and ``rot`` ``(N, 3, 3)`` (or
    ``None``) in the model's reference frame; ``limits`` ``(n, 2)`` rad or ``None``.
    """

    model: KinematicModel
    pf: Array
    pos: Array
    rot: Array | None
    limits: Array | None
    max_iter: int

    def rotations(self, idx: NDArray[np.int64]) -> Array | None:
        """The orientations of targets ``idx`` (``None`` for position-only targets)."""
        return None if self.rot is None else self.rot[idx]


def _retry_unsolved(
    best: _Attempts, targets: _Targets, seeds: Array, retry: NDArray[np.bool_]
) -> None:
    """The retries of :mod:`calib.ik` ("Seeding") for the unsolved targets marked ``retry``."""
    tol = best.tol
    model, pf, pos, limits, max_iter = (
        targets.model,
        targets.pf,
        targets.pos,
        targets.limits,
        targets.max_iter,
    )
    _retry_from_solved(best, targets, retry)
    bad = best.unsolved() & retry
    if np.any(bad):
        # Retry 2: continuation from the reference seed along a straight line to each target.
        idx = np.flatnonzero(bad)
        qc, pc, rc, ic = _continuation(
            model,
            seeds[idx],
            pf,
            pos[idx],
            targets.rotations(idx),
            limits,
            tol,
            max_iter,
        )
        best.merge(idx, qc, pc, rc, ic, _raw_configuration(model, qc))

    bad = best.unsolved() & retry
    if np.any(bad):
        # Retry 3: multi-start from the grid configurations (in the reference configuration)
        # whose poses are nearest each target; a wider second round for what is left.
        for n_starts in (12, 48):
            idx = np.flatnonzero(bad)
            if idx.size == 0:
                break
            qg, pg, rg, ig, cg = _multistart(
                model,
                pf,
                pos[idx],
                targets.rotations(idx),
                best.reference_configuration,
                limits,
                tol,
                max_iter,
                best.check_configuration,
                n_starts=n_starts,
            )
            best.merge(idx, qg, pg, rg, ig, cg)
            bad = best.unsolved() & retry


def _retry_from_solved(best: _Attempts, targets: _Targets, retry: NDArray[np.bool_]) -> None:
    """Retry 1: seed chaining from the nearest solved target in the reference configuration.

    Distance: position plus 0.3 m per rad of orientation; batched, in up to four rounds so
    that newly solved targets seed their neighbours; a target never retries the same source.
    """
    pos, rot = targets.pos, targets.rot
    bad = best.unsolved() & retry
    if not np.any(bad):
        return
    tried: dict[int, set[int]] = {}
    for _ in range(4):
        good = np.flatnonzero(best.converged & best.configuration_ok)
        idx = np.flatnonzero(bad)
        if good.size == 0 or idx.size == 0:
            break
        dist = np.linalg.norm(pos[idx, None] - pos[None, good], axis=2)
        if rot is not None:
            dist = dist + _rotation_distance_m(rot[idx], rot[good])
        for row, k in enumerate(idx):
            for j in tried.get(int(k), ()):
                at = np.searchsorted(good, j)
                if at < good.size and good[at] == j:
                    dist[row, at] = np.inf
        pick = np.argmin(dist, axis=1)
        fresh = np.isfinite(dist[np.arange(idx.size), pick])
        if not np.any(fresh):
            break
        idx, src = idx[fresh], good[pick[fresh]]
        for k, j in zip(idx, src, strict=True):
            tried.setdefault(int(k), set()).add(int(j))
        qn, pn, rn, itn = _lm(
            targets.model,
            best.q[src],
            targets.pf,
            pos[idx],
            targets.rotations(idx),
            limits=targets.limits,
            tol=best.tol,
            max_iter=targets.max_iter,
        )
        best.merge(idx, qn, pn, rn, itn, _raw_configuration(targets.model, qn))
        bad = best.unsolved() & retry


def _rotation_distance_m(a: Array, b: Array) -> Array:
    """``(K, G)`` seed distance of orientations ``a[k]``, ``b[g]``: 0.3 m per rad of angle."""
    tr = np.einsum("kij,gij->kg", a, b)
    return 0.3 * np.arccos(np.clip(0.5 * (tr - 1.0), -1.0, 1.0))


def _continuation(
    model: KinematicModel,
    seeds: Array,
    pf: Array,
    pos: Array,
    rot: Array | None,
    limits: Array | None,
    tol: float,
    max_iter: int,
    steps: int = 8,
) -> tuple[Array, Array, Array, NDArray[np.int64]]:
    """Track targets moved in ``steps`` stages from the seeds' poses to the real ones."""
    start = model.forward(seeds)
    p0 = _flange_points(start, pf)
    w0 = None
    if rot is not None:
        w0 = tf.matrix_to_rotvec(rot @ np.swapaxes(start[:, :3, :3], 1, 2))
    q = seeds.copy()
    iters = np.zeros(seeds.shape[0], dtype=np.int64)

    for s in range(1, steps + 1):
        f = s / steps
        last = s == steps
        ps = p0 + f * (pos - p0)
        rs = None if rot is None else tf.rotvec_to_matrix(f * w0) @ start[:, :3, :3]
        q, perr, rerr, it = _lm(
            model,
            q,
            pf,
            ps,
            rs,
            limits=limits,
            tol=tol if last else 1e-6,
            max_iter=max_iter if last else 30,
        )
        iters += it
    return q, perr, rerr, iters


#: Start grids of :func:`_multistart` (grid, flange poses) by model and configuration filter.
_GRID_CACHE: dict[tuple, tuple[Array, Array]] = {}


_GRID_CACHE_SIZE = 8


def _start_grid(model: KinematicModel, ref: Array, check_cfg: bool) -> tuple[Array, Array]:
    """The regular start grid of :func:`_multistart` and its flange poses (reference frame).

    Depends only on the model's parameters and the configuration filter, so it is computed
    once per (model, ``ref``, ``check_cfg``) and reused (read-only arrays).
    """
    key = (
        model.dh.tobytes(),
        np.asarray(model.beta).tobytes(),
        tuple(model.hayati),
        model.base.tobytes(),
        model.tool.tobytes(),
        model.joint_limits.tobytes(),
        np.asarray(ref).tobytes() if check_cfg else b"",
        bool(check_cfg),
    )
    hit = _GRID_CACHE.get(key)
    if hit is not None:
        return hit
    lo, hi = model.joint_limits[:, 0], model.joint_limits[:, 1]
    n = model.n_joints
    if n == 6:
        counts: tuple[int, ...] = (7, 6, 6, 5, 5, 3)
    else:
        counts = (max(2, int(20000 ** (1.0 / n))),) * n
    axes = [lo[i] + (np.arange(c) + 0.5) / c * (hi[i] - lo[i]) for i, c in enumerate(counts)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, n)
    frames = model.frames(grid)
    if check_cfg:
        keep = _config_ok(np.sign(_indicators(frames)).astype(np.int64), ref)
        grid, frames = grid[keep], frames[keep]
    flange = frames[:, -1] @ model.tool
    grid.setflags(write=False)
    flange.setflags(write=False)
    if len(_GRID_CACHE) >= _GRID_CACHE_SIZE:
        _GRID_CACHE.clear()
    _GRID_CACHE[key] = (grid, flange)
    return grid, flange


def _multistart(
    model: KinematicModel,
    pf: Array,
    pos: Array,
    rot: Array | None,
    ref: Array,
    limits: Array | None,
    tol: float,
    max_iter: int,
    check_cfg: bool,
    n_starts: int = 12,
) -> tuple[Array, Array, Array, NDArray[np.int64], NDArray[np.int64]]:
    """LM from the ``n_starts`` grid configurations whose flange pose is nearest each target.

    The grid is regular inside the joint limits (7 x 6 x 6 x 5 x 5 x 3 nodes for six joints,
    about 20000 nodes for other chains; no randomness), kept only where its configuration signs
    match ``ref`` (6-joint arms). Distance: position (m) plus 0.3 m per
    rad of rotation when orientations are given. Returns the best attempt per target.
    """
    n = model.n_joints
    grid, flange = _start_grid(model, ref, check_cfg)
    pts = _flange_points(flange, pf)
    n_t = pos.shape[0]
    dist = np.linalg.norm(pts[None] - pos[:, None], axis=2)
    if rot is not None:
        dist = dist + _rotation_distance_m(rot, flange[:, :3, :3])
    k = min(n_starts, grid.shape[0])
    near = np.argsort(dist, axis=1)[:, :k]
    starts = grid[near].reshape(-1, n)
    rep_pos = np.repeat(pos, k, axis=0)
    rep_rot = None if rot is None else np.repeat(rot, k, axis=0)
    q, perr, rerr, it = _lm(
        model, starts, pf, rep_pos, rep_rot, limits=limits, tol=tol, max_iter=max_iter
    )
    cfg = _raw_configuration(model, q)
    ok = _config_ok(cfg, ref) | (not check_cfg)
    conv = (perr <= tol) & (rerr <= tol)
    score = np.where(conv & ok, 0.0, np.where(conv, 1.0, 2.0)) + np.minimum(perr + rerr, 0.5)
    best = np.argmin(score.reshape(n_t, k), axis=1) + np.arange(n_t) * k
    return q[best], perr[best], rerr[best], it.reshape(n_t, k).sum(axis=1), cfg[best]


def _solve_chained(
    model: KinematicModel,
    seed: Array,
    pf: Array,
    pos: Array,
    rot: Array | None,
    limits: Array | None,
    tol: float,
    max_iter: int,
) -> tuple[Array, Array, Array, NDArray[np.int64]]:
    n_t = pos.shape[0]
    q = np.empty((n_t, model.n_joints))
    perr, rerr = np.empty(n_t), np.empty(n_t)
    iters = np.zeros(n_t, dtype=np.int64)
    prev = seed[None]
    for k in range(n_t):
        rk = None if rot is None else rot[k : k + 1]
        qk, pk, rrk, ik = _lm(
            model, prev, pf, pos[k : k + 1], rk, limits=limits, tol=tol, max_iter=max_iter
        )
        if not (pk[0] <= tol and rrk[0] <= tol):
            qc, pc, rc, ic = _continuation(
                model, prev, pf, pos[k : k + 1], rk, limits, tol, max_iter
            )
            ik = ik + ic
            if pc[0] + rc[0] < pk[0] + rrk[0]:
                qk, pk, rrk = qc, pc, rc
        q[k], perr[k], rerr[k], iters[k] = qk[0], pk[0], rrk[0], ik[0]
        if pk[0] <= tol and rrk[0] <= tol:
            prev = qk
    return q, perr, rerr, iters
