"""Closed-form rigid registrations.

SVD (Arun/Kabsch/Umeyama), quaternion (Horn), Rodrigues (Cayley) and the three-point
intermediate frame.

Every solver receives the centred sets ``A = P - mean(P)`` (source) and ``B = Q - mean(Q)``
(target) and returns the rotation ``R`` with ``B ~ A R^T``; unless stated otherwise the
translation is ``t = mean(Q) - R mean(P)``. ``svd_rotation`` and ``quaternion_rotation`` are
vectorised over a leading batch axis.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from calib import transforms as tf
from calib.errors import InvalidInputError
from calib.registration._checks import Geometry
from calib.registration._vec import eigh, eigvalsh, norm3, solve
from calib.registration.errors import DegenerateGeometryError

__all__ = [
    "quaternion_rotation",
    "rodrigues_rotation",
    "svd_rotation",
    "three_point_frames",
    "three_point_indices",
]

Array = NDArray[np.float64]

# The Klein four-group {I, Rx(pi), Ry(pi), Rz(pi)}: some member brings any rotation within 120 deg.
_FLIPS = (
    np.eye(3),
    np.diag([1.0, -1.0, -1.0]),
    np.diag([-1.0, 1.0, -1.0]),
    np.diag([-1.0, -1.0, 1.0]),
)
_FLIP_STACK = np.stack(_FLIPS)
_FLIP_SIGNS = tuple(tuple(np.diag(f).tolist()) for f in _FLIPS)
_EYE3 = np.eye(3)
_EYE3.flags.writeable = False


def svd_rotation(geo: Geometry) -> Array:
    """Arun/Kabsch rotation with Umeyama's reflection guard.

    With ``H = A^T B = U S V^T``: ``R = V diag(1, 1, d) U^T``, ``d = sign(det U det V)``
    (Umeyama 1991, eq. 40). ``det H`` is never used: it is zero for coplanar points.
    """
    if geo.vt.ndim == 2:  # single problem: d = +-1, multiplying by +1 is exact and skipped
        vd = geo.vt.T.copy()
        if geo.d < 0:
            vd[:, 2] *= -1.0
        return vd @ geo.u.T
    v = np.swapaxes(geo.vt, -1, -2)
    vd = v.copy()
    vd[..., :, 2] *= geo.d[..., None]
    return vd @ np.swapaxes(geo.u, -1, -2)


def _horn_matrix(h: Array) -> Array:
    """Horn's 4x4 symmetric matrix ``N`` from ``H = A^T B`` (Horn 1987, eq. 20), batched."""
    sxx, sxy, sxz = h[..., 0, 0], h[..., 0, 1], h[..., 0, 2]
    syx, syy, syz = h[..., 1, 0], h[..., 1, 1], h[..., 1, 2]
    szx, szy, szz = h[..., 2, 0], h[..., 2, 1], h[..., 2, 2]
    rows = [
        [sxx + syy + szz, syz - szy, szx - sxz, sxy - syx],
        [syz - szy, sxx - syy - szz, sxy + syx, szx + sxz],
        [szx - sxz, sxy + syx, -sxx + syy - szz, syz + szy],
        [sxy - syx, szx + sxz, syz + szy, -sxx - syy + szz],
    ]
    return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)


def _unit_quaternion_matrix(qw: float, qx: float, qy: float, qz: float) -> Array:
    """``(3, 3)`` rotation of a unit quaternion ``(w, x, y, z)``, in scalars.

    Not renormalised (unlike :func:`calib.transforms.quaternion_to_matrix`): an eigenvector
    from ``eigh`` is unit already.
    """
    return np.array(
        [
            [1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qw * qz), 2 * (qx * qz + qw * qy)],
            [2 * (qx * qy + qw * qz), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qw * qx)],
            [2 * (qx * qz - qw * qy), 2 * (qy * qz + qw * qx), 1 - 2 * (qx * qx + qy * qy)],
        ]
    )


def quaternion_rotation(a_c: Array, b_c: Array, h: Array | None = None) -> tuple[Array, Array]:
    """Horn's closed form: the unit quaternion maximising ``q^T N q``.

    ``N`` is the 4x4 symmetric matrix built from ``H = A^T B`` (Horn 1987, "Closed-form solution
    of absolute orientation using unit quaternions", JOSA A 4(4), eq. 20); the optimal rotation's
    quaternion ``(w, x, y, z)`` is the eigenvector of its largest eigenvalue. Exact at 180 deg
    (then ``w = 0``). Returns the rotation and the eigenvalues (ascending).

    ``h``, if given, is ``A^T B`` already formed (e.g. ``Geometry.h``).
    """
    if h is None:
        h = np.swapaxes(a_c, -1, -2) @ b_c
    if h.ndim == 2:  # single problem: N scaled by max |N_ij| in scalars, the same operations
        (sxx, sxy, sxz), (syx, syy, syz), (szx, szy, szz) = h.tolist()
        rows = (
            (sxx + syy + szz, syz - szy, szx - sxz, sxy - syx),
            (syz - szy, sxx - syy - szz, sxy + syx, szx + sxz),
            (szx - sxz, sxy + syx, -sxx + syy - szz, syz + szy),
            (sxy - syx, szx + sxz, syz + szy, -sxx - syy + szz),
        )
        scale_f = max(abs(x) for row in rows for x in row)
        if scale_f > 0:  # (all-zero N: numpy's 0/0 below, with its warning and NaN)
            w, v = eigh(np.array([[x / scale_f for x in row] for row in rows]))
            return _unit_quaternion_matrix(*v[:, 3].tolist()), w * scale_f
        n = np.array(rows)
    else:
        n = _horn_matrix(h)
    scale = np.max(np.abs(n), axis=(-1, -2), keepdims=True)
    w, v = np.linalg.eigh(n / scale)
    q = v[..., :, 3]
    if q.ndim == 1:
        return _unit_quaternion_matrix(*q.tolist()), w * scale[..., 0]
    return tf.quaternion_to_matrix(q), w * scale[..., 0]


def rodrigues_rotation(
    a_c: Array, b_c: Array, h: Array | None = None
) -> tuple[Array, dict[str, Any]]:
    """Rotation from the Cayley (Rodrigues) parameterisation by linear least squares.

    With ``R = (I - [u]x)^-1 (I + [u]x)``, ``u = tan(theta/2) n`` (Rodrigues' vector),
    ``b = R a`` becomes linear: ``b - a = u x (a + b) = -[a + b]x u``. Stacking the points gives
    the normal equations ``sum(|c|^2 I - c c^T) u = sum c x d`` with ``c = a + b``, ``d = b - a``.

    ``|u| -> inf`` at 180 deg (the known singularity). It is avoided by solving for
    ``R' = R F^T`` with the source pre-rotated by a half-turn ``F`` from ``{I, Rx(pi), Ry(pi),
    Rz(pi)}``: these multiply the quaternion by ``1, i, j, k``, permuting its components, so one
    of them leaves ``|w| >= 1/2`` (angle <= 120 deg, ``|u| <= sqrt(3)``). The start whose normal
    matrix is best conditioned (largest ratio of its smallest eigenvalue to the largest
    eigenvalue of all four starts) is used and
    ``R = R' F``, with the Cayley transform in closed form,
    ``R' = I + 2 ([u]x + [u]x^2) / (1 + |u|^2)`` (``|u| <= sqrt(3)`` here, so it is well
    conditioned).

    The sums are formed from 3x3 moments: with ``S_a = A^T A``, ``S_b = B^T B`` and
    ``H = A^T B``, ``sum c c^T = S_a + S_b + H + H^T`` and ``sum c x d = 2 sum a x b =
    2 (H_23 - H_32, H_31 - H_13, H_12 - H_21)``; a half-turn ``F`` maps ``S_a -> F S_a F^T``
    and ``H -> F H``.
    """
    if h is None:
        h = a_c.T @ b_c
    f = _FLIP_STACK
    hf = f @ h  # (4, 3, 3)
    sa = f @ (a_c.T @ a_c) @ f  # half-turns are symmetric: F^T = F
    cc = sa + b_c.T @ b_c + hf + hf.transpose(0, 2, 1)
    m = cc.trace(axis1=1, axis2=2)[:, None, None] * _EYE3 - cc
    eig = eigvalsh(m)
    # The best-conditioned start (smallest angle left for R'); at 180 deg the identity start is
    # exactly singular (all a + R a are parallel to the axis). Each start's smallest eigenvalue
    # is measured against the largest eigenvalue of all starts, not its own: a start whose
    # m is nothing but noise (planar points turned by a half-turn about an axis in their plane:
    # every a + F b is about 0) has noise eigenvalues of similar size, a good ratio of its own,
    # and a rotation 50 deg or more off.
    # A start can have m = 0 exactly (mirrored data b = -F a: every a + F b vanishes); it
    # counts as 0.
    eig_l = eig.tolist()
    top = max(hi for _, _, hi in eig_l)
    ratio = [lo / top if top > 0 else 0.0 for lo, _, _ in eig_l]
    best = (1 - 1e-9) * max(ratio)
    k = next(i for i, x in enumerate(ratio) if x >= best)  # ties: first, unit-free
    e_lo, _, e_hi = eig_l[k]
    if not e_lo > 1e-14 * e_hi:
        raise DegenerateGeometryError(
            "rodrigues: the Cayley normal matrix is singular for every half-turn start "
            f"(eigenvalues {eig_l[k]}); add non-collinear points"
        )
    (_, h01, h02), (h10, _, h12), (h20, h21, _) = hf[k].tolist()
    rhs = np.array([2.0 * (h12 - h21), 2.0 * (h20 - h02), 2.0 * (h01 - h10)])
    u = solve(m[k], rhs)
    u0, u1, u2 = u.tolist()
    # R' = (I - [u]x)^-1 (I + [u]x) = I + 2 ([u]x + [u]x^2) / (1 + |u|^2) with
    # [u]x^2 = u u^T - |u|^2 I (the Cayley transform in closed form), then R = R' F: F's
    # diagonal signs multiply the columns.
    n2 = u0 * u0 + u1 * u1 + u2 * u2
    f = 2.0 / (1.0 + n2)
    s0, s1, s2 = _FLIP_SIGNS[k]
    r = np.array(
        [
            [(1.0 + f * (u0 * u0 - n2)) * s0, f * (u0 * u1 - u2) * s1, f * (u0 * u2 + u1) * s2],
            [f * (u1 * u0 + u2) * s0, (1.0 + f * (u1 * u1 - n2)) * s1, f * (u1 * u2 - u0) * s2],
            [f * (u2 * u0 - u1) * s0, f * (u2 * u1 + u0) * s1, (1.0 + f * (u2 * u2 - n2)) * s2],
        ]
    )
    return r, {"cayley_vector": u, "half_turn": ("none", "x", "y", "z")[k]}


def three_point_indices(a_c: Array) -> tuple[int, int, int]:
    """A well-spread triple of point indices, found in O(N).

    The point farthest from the centroid, the point farthest from it, and the point farthest
    from the line through those two.
    """
    add = np.add.reduce  # np.sum(., axis=1) without its wrapper; np.outer(x, e) = x[:, None] e
    i = int(add(a_c * a_c, axis=1).argmax())
    dj = a_c - a_c[i]
    j = int(add(dj * dj, axis=1).argmax())
    e = dj[j]  # = a_c[j] - a_c[i]
    e = e / norm3(e)
    perp = dj - (dj @ e)[:, None] * e
    k = int(add(perp * perp, axis=1).argmax())
    return i, j, k


_Vec = tuple[float, float, float]


def _frame(p: list[list[float]], name: str, tol: float) -> tuple[_Vec, _Vec, _Vec, _Vec]:
    """Centroid and orthonormal frame axes ``x, y, z`` of a triangle (three rows, scalars).

    ``x`` along ``p1 - p0``, ``z`` the normal ``x x (p2 - p0)``, ``y = z x x``; the arithmetic on
    the triangle's centred corners, in Python floats (numpy's per-call cost on 3-vectors is many
    times the arithmetic).
    """
    (a0, a1, a2), (b0, b1, b2), (c0, c1, c2) = p
    m0, m1, m2 = (a0 + b0 + c0) / 3.0, (a1 + b1 + c1) / 3.0, (a2 + b2 + c2) / 3.0
    # x = (p1 - c) - (p0 - c), y0 = (p2 - c) - (p0 - c): the edges of the centred triangle
    p00, p01, p02 = a0 - m0, a1 - m1, a2 - m2
    x0, x1, x2 = (b0 - m0) - p00, (b1 - m1) - p01, (b2 - m2) - p02
    y0, y1, y2 = (c0 - m0) - p00, (c1 - m1) - p01, (c2 - m2) - p02
    lx = math.sqrt(x0 * x0 + x1 * x1 + x2 * x2)
    z0, z1, z2 = x1 * y2 - x2 * y1, x2 * y0 - x0 * y2, x0 * y1 - x1 * y0
    lz = math.sqrt(z0 * z0 + z1 * z1 + z2 * z2)
    if not (lx > 0) or lz <= tol * max(lx, math.sqrt(y0 * y0 + y1 * y1 + y2 * y2)) ** 2:
        raise DegenerateGeometryError(
            f"three_point: the chosen {name} points are (nearly) collinear (|cross| / |edge|^2 = "
            f"{lz / max(lx, 1e-300) ** 2:.3g}); choose a triple that spans a triangle "
            "(option indices=(i, j, k))"
        )
    x0, x1, x2 = x0 / lx, x1 / lx, x2 / lx
    z0, z1, z2 = z0 / lz, z1 / lz, z2 / lz
    y = (z1 * x2 - z2 * x1, z2 * x0 - z0 * x2, z0 * x1 - z1 * x0)
    return (m0, m1, m2), (x0, x1, x2), y, (z0, z1, z2)


def three_point_frames(
    a: Array,
    b: Array,
    a_c: Array,
    indices: tuple[int, int, int] | None = None,
    *,
    tol: float = 1e-6,
) -> tuple[Array, Array, dict[str, Any]]:
    """The intermediate-frame method: one frame per point set from the same three points.

    ``F = [x, z x x, z]`` with ``x = (p2 - p1)/|.|`` and ``z = x x (p3 - p1)/|.|``; then
    ``R = F_t F_s^T`` and the translation maps the source triangle's centroid onto the target's.
    Only three points are used, so the answer depends on which three (option ``indices``).
    """
    n = a.shape[0]
    if indices is None:
        idx = three_point_indices(a_c)
    else:
        try:
            idx = tuple(int(i) for i in indices)
        except (TypeError, ValueError):
            raise InvalidInputError(f"indices: expected three integers, got {indices!r}") from None
        if len(idx) != 3 or len(set(idx)) != 3 or not all(-n <= i < n for i in idx):
            raise InvalidInputError(
                f"indices: expected three distinct point indices in [0, {n}), got {indices!r}"
            )
    sel = list(idx)
    cs, xs, ys, zs = _frame(a.take(sel, axis=0).tolist(), "source", tol)
    ct, xt, yt, zt = _frame(b.take(sel, axis=0).tolist(), "target", tol)
    # R = F_t F_s^T with F = [x, y, z] (columns): R_ij = xt_i xs_j + yt_i ys_j + zt_i zs_j.
    r = [[xt[i] * xs[j] + yt[i] * ys[j] + zt[i] * zs[j] for j in range(3)] for i in range(3)]
    t = [ct[i] - (r[i][0] * cs[0] + r[i][1] * cs[1] + r[i][2] * cs[2]) for i in range(3)]
    out = np.array([*r, t])
    return out[:3], out[3], {"indices": idx}
