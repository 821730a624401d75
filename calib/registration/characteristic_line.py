"""Characteristic-line coincidence registration (Liu et al., Sensors 2016, section 3.1).

Liu, Zhang, Qu & Shi, Sensors 2016, 16, 239, equations (1) to (12).

Two characteristic lines ``A`` and ``B`` are built in the source cloud ``M`` and the same lines
``A'``, ``B'`` in the target cloud ``N``. Three coincidence steps rotate ``M``:

1. about the axis ``C1`` perpendicular to ``A`` and ``A'`` through the centre of ``A`` by the
   angle between them, so that ``A || A'`` (cloud ``M1``);
2. the same for ``B`` and ``B'`` (cloud ``M2``);
3. about line ``B`` (now parallel to ``B'``) by the angle that brings ``A`` parallel to ``A'``
   again (cloud ``M3``).

Each step is the paper's equation (8): ``Trt = T(-x,-y,-z) Rx(-alpha) Ry(beta) Rz(theta)
Ry(-beta) Rx(alpha) T(x,y,z)``: translate the axis to the origin (1), rotate it by ``alpha``
about X into the XOZ plane (2), by ``-beta`` about Y onto Z (3), rotate by ``theta`` about Z (4),
and undo (5)-(7). The matrices are implemented exactly as printed, with
``cos(alpha) = c/sqrt(b^2+c^2)``, ``sin(alpha) = b/sqrt(b^2+c^2)``,
``cos(beta) = sqrt(b^2+c^2)/|C|``, ``sin(beta) = a/|C|`` for the axis ``C = (a, b, c)``.
The printed ``Rz(theta) = [[cos, sin], [-sin, cos]]`` turns by ``-theta`` in the right-handed
sense, so the axis is oriented ``C = A' x A`` (then ``A`` turns onto ``A'``). Equation (12) adds
the translation that makes the line centres coincide.

Departures, each needed for a correct answer in general position and each reducing to the paper
in its setting:

* ``theta`` is ``atan2(|A x A'|, A.A')`` (same value as the paper's ``arccos``, accurate near 0
  and 180 deg).
* Step 3 uses the angle between the projections of ``A`` and ``A'`` onto the plane perpendicular
  to ``B``; the paper's lines are perpendicular cube diagonals, where this is the plain angle.
* Singular cases: ``b = c = 0`` (axis along X) takes ``alpha = 0``, ``beta = +-90 deg``; lines
  already parallel take ``theta = 0``; anti-parallel lines turn by 180 deg about an axis
  perpendicular to the line (for ``B``: the part of ``A'`` perpendicular to ``B``, so ``A`` stays
  parallel to ``A'``).
* The translation uses the mean of the centres of all characteristic lines by default
  (``translation_from="lines"``); ``"line_a"`` is the paper's literal choice (centres of A, A').
* The arithmetic runs on centred coordinates (the parameters are reported in the caller's frame).

Check against the paper: eqs. (2)-(3) applied to the axis vectors printed in Table 1 give the
printed alpha and beta; the paper prints their magnitudes (signed here, ``alpha = atan2(b, c)``,
``beta = atan2(a, sqrt(b^2 + c^2))``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from calib.registration._checks import DegenerateGeometryError
from calib.registration._vec import cross3, norm3

__all__ = [
    "CoincidenceStep",
    "coincidence_table",
    "default_lines",
    "step_matrix",
]

Array = NDArray[np.float64]

_TINY = 1e-13  # relative: |A x A'| below this times |A||A'| counts as (anti-)parallel

# 13 directions of the principal frame: 3 axes, 6 face diagonals, 4 space diagonals (one sign).
_DIRS = np.array(
    [v for v in np.ndindex(3, 3, 3) if v > (1, 1, 1)], dtype=np.float64
) - 1.0


_cross = cross3
_norm = norm3


@dataclass(frozen=True)
class CoincidenceStep:
    """Parameters of one coincidence step (the rows of the paper's Table 1).

    Attributes:
        index: 1, 2 or 3.
        line: the line brought into coincidence ("A", "B", "A").
        center: ``(a0, b0, c0)``, point the rotation axis passes through (source frame, length
            unit of the input), eq. (1).
        axis: ``(a, b, c)`` the rotation axis vector ``C`` as computed (steps 1-2: ``A' x A`` of
            the line vectors, squared length unit; step 3: the vector of line ``B``).
        alpha: eq. (2) angle about X (rad).
        beta: eq. (3) angle about Y (rad).
        theta: eq. (4) angle about Z (rad).
        matrix: ``(4, 4)`` ``Trt_k`` of eq. (8)/(10)/(11) in the source frame.
    """

    index: int
    line: str
    center: Array
    axis: Array
    alpha: float
    beta: float
    theta: float
    matrix: Array


def _rx(a_cos: float, a_sin: float) -> Array:
    return np.array([[1, 0, 0, 0], [0, a_cos, -a_sin, 0], [0, a_sin, a_cos, 0], [0, 0, 0, 1.0]])


def _ry_neg(b_cos: float, b_sin: float) -> Array:
    """Eq. (3) as printed: ``[[cos b, 0, sin(-b)], [0, 1, 0], [-sin(-b), 0, cos b]]``."""
    return np.array([[b_cos, 0, -b_sin, 0], [0, 1, 0, 0], [b_sin, 0, b_cos, 0], [0, 0, 0, 1.0]])


def _rz(t_cos: float, t_sin: float) -> Array:
    """Eq. (4) as printed: ``[[cos t, sin t], [-sin t, cos t]]``."""
    return np.array([[t_cos, t_sin, 0, 0], [-t_sin, t_cos, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def _shift(v: Array) -> Array:
    m = np.eye(4)
    m[:3, 3] = v
    return m


def step_matrix(center: Array, axis: Array, theta: float) -> tuple[Array, float, float]:
    """Equation (8): ``Trt = T(-x) Rx(-alpha) Ry(beta) Rz(theta) Ry(-beta) Rx(alpha) T(x)``.

    Args:
        center: ``(a0, b0, c0)`` a point on the rotation axis.
        axis: ``C = (a, b, c)``, any non-zero length.
        theta: eq. (4) angle (rad); the printed ``Rz`` turns by ``-theta`` about ``C``.

    Returns:
        ``(Trt (4, 4), alpha, beta)`` with the angles in rad.
    """
    a, b, c = (float(x) for x in axis)
    rbc = math.hypot(b, c)
    norm = math.sqrt(a * a + rbc * rbc)
    if rbc > _TINY * norm:
        ca, sa = c / rbc, b / rbc  # eq. (2)
    else:  # axis along +-X: the XOZ-plane rotation is the identity
        ca, sa = 1.0, 0.0
    cb, sb = rbc / norm, a / norm  # eq. (3)
    alpha = math.atan2(sa, ca)
    beta = math.atan2(sb, cb)
    ct, st = math.cos(theta), math.sin(theta)
    t_in = _shift(-np.asarray(center, dtype=np.float64))  # eq. (1)
    t_out = _shift(np.asarray(center, dtype=np.float64))  # eq. (7)
    rx_pos = _rx(ca, sa)  # eq. (2)
    rx_neg = _rx(ca, -sa)  # eq. (6)
    ry_neg = _ry_neg(cb, sb)  # eq. (3)
    ry_pos = _ry_neg(cb, -sb)  # eq. (5)
    m = t_out @ rx_neg @ ry_pos @ _rz(ct, st) @ ry_neg @ rx_pos @ t_in
    return m, alpha, beta


def _perp_axis(u: Array, prefer: Array | None = None) -> Array:
    """A vector perpendicular to ``u``: ``prefer`` minus its component along ``u`` if usable."""
    un = u / _norm(u)
    if prefer is not None:
        p = prefer - (prefer @ un) * un
        if _norm(p) > 1e-6 * _norm(prefer):
            return p
    e = np.zeros(3)
    e[int(np.argmin(np.abs(un)))] = 1.0
    return _cross(un, e)


def _align_step(
    u: Array, v: Array, center: Array, prefer: Array | None
) -> tuple[Array, Array, float]:
    """Axis ``C = v x u`` and angle so that the printed step turns ``u`` onto ``v``."""
    cvec = _cross(v, u)
    nc = _norm(cvec)
    dot = float(u @ v)
    scale = _norm(u) * _norm(v)
    if nc > _TINY * scale:
        return cvec, center, math.atan2(nc, dot)
    if dot > 0:  # already parallel: identity step about Z
        return np.array([0.0, 0.0, 1.0]), center, 0.0
    return _perp_axis(u, prefer), center, float(np.pi)  # anti-parallel: half turn


def _line(points: Array, idx: Array) -> tuple[Array, Array, float]:
    """Centre, vector and extent of a characteristic line through ``points[idx]``.

    Two indices: the segment ``p[i1] - p[i0]``. More: the least-squares line (centroid and
    principal direction), oriented from the first to the last point, with vector length equal to
    the points' extent along it.
    """
    p = points[idx]
    if len(idx) == 2:
        vec = p[1] - p[0]
        return 0.5 * (p[0] + p[1]), vec, _norm(vec)
    c = p.mean(axis=0)
    _, _, vt = np.linalg.svd(p - c, full_matrices=False)
    d = vt[0]
    if (p[-1] - p[0]) @ d < 0:
        d = -d
    proj = (p - c) @ d
    ext = float(proj.max() - proj.min())
    return c, d * ext, ext


def default_lines(a_c: Array) -> tuple[tuple[int, int], tuple[int, int]]:
    """The two characteristic lines chosen from the point set's extent.

    Candidates are the extreme points of the centred set along 13 directions of its principal
    frame (3 axes, 6 face diagonals, 4 space diagonals: for a cube these are its corners and
    edge/face extremes). Line A is the longest candidate pair (a diagonal of the cloud); line B
    the pair maximising ``|B x A_hat|``, the extent across A (another diagonal), so the two lines
    are long and far from parallel, as the paper's cube diagonals are. Ties (within 1e-9
    relative) go to the longer pair, then to the lower point indices.
    """
    _, _, vt = np.linalg.svd(a_c, full_matrices=False)
    proj = a_c @ (vt.T @ _DIRS.T)
    cand = np.unique(np.concatenate([np.argmax(proj, axis=0), np.argmin(proj, axis=0)]))
    p = a_c[cand]
    diff = p[None, :, :] - p[:, None, :]
    length2 = np.sum(diff * diff, axis=-1)
    # Near-ties (a cube has four equal diagonals) are broken by index order, then by length, so
    # the choice does not depend on rounding and hence not on the unit.
    upper = np.triu(np.ones_like(length2, dtype=bool), 1)
    tie = 1e-9
    first = np.flatnonzero(upper & (length2 >= (1 - tie) * length2.max()))[0]
    i, j = np.unravel_index(int(first), length2.shape)
    ahat = diff[i, j] / np.sqrt(length2[i, j])
    along = diff @ ahat
    across = np.where(upper, length2 - along * along, -1.0)
    near = upper & (across >= (1 - tie) * across.max())
    score = np.where(near, length2, -1.0)
    best = np.flatnonzero(score >= (1 - tie) * score.max())[0]
    k, m = np.unravel_index(int(best), across.shape)
    ii, jj, kk, mm = (int(cand[x]) for x in (i, j, k, m))
    return (min(ii, jj), max(ii, jj)), (min(kk, mm), max(kk, mm))


def _parse_lines(lines: Any, n: int) -> list[Array]:
    try:
        out = [np.asarray(line, dtype=np.int64).reshape(-1) for line in lines]
    except (TypeError, ValueError):
        raise ValueError(
            "lines: expected two sequences of point indices, e.g. ((0, 7), (3, 4)) for two point "
            f"pairs or longer index lists for fitted lines; got {lines!r}"
        ) from None
    if len(out) != 2:
        raise ValueError(f"lines: expected exactly two characteristic lines, got {len(out)}")
    for k, idx in enumerate(out):
        if idx.size < 2 or len(set(idx.tolist())) != idx.size:
            raise ValueError(
                f"lines[{k}]: needs at least 2 distinct point indices, got {idx.tolist()}"
            )
        if np.any(idx < -n) or np.any(idx >= n):
            raise ValueError(f"lines[{k}]: indices {idx.tolist()} out of range for {n} points")
        out[k] = np.where(idx < 0, idx + n, idx)
    return out


def solve(
    a: Array,
    b: Array,
    a_c: Array,
    b_c: Array,
    ca: Array,
    cb: Array,
    *,
    lines: Sequence[Sequence[int]] | None = None,
    translation_from: str = "lines",
    min_line_fraction: float = 1e-6,
    parallel_tol: float = 1e-6,
) -> tuple[Array, Array, dict[str, Any]]:
    """Characteristic-line coincidence (eqs. 1-12). See the module docstring.

    Args:
        a: ``(N, 3)`` source points.
        b: ``(N, 3)`` target points.
        a_c: ``a - ca``.
        b_c: ``b - cb``.
        ca: source centroid.
        cb: target centroid.
        lines: two index sequences (pairs, or longer for fitted lines); default
            :func:`default_lines`.
        translation_from: ``"lines"`` (mean of all line centres), ``"line_a"`` (the paper's
            centres of A and A') or ``"centroid"`` (all points).
        min_line_fraction: a line shorter than this fraction of the point set's extent is
            rejected as too short.
        parallel_tol: lines whose directions' sine is below this are rejected as parallel.

    Returns:
        ``(R, t, details)``; ``details["steps"]`` is a tuple of three :class:`CoincidenceStep`.

    Raises:
        DegenerateGeometryError: lines parallel or too short.
    """
    if translation_from not in ("lines", "line_a", "centroid"):
        raise ValueError(
            f"translation_from: expected 'lines', 'line_a' or 'centroid', got {translation_from!r}"
        )
    n = a.shape[0]
    idx = [np.array(x) for x in default_lines(a_c)] if lines is None else _parse_lines(lines, n)
    extent = 2.0 * float(np.sqrt(np.max(np.sum(a_c * a_c, axis=1))))
    src = [_line(a_c, i) for i in idx]
    tgt = [_line(b_c, i) for i in idx]
    for name, ls in (("source", src), ("target", tgt)):
        for k, (_, _, ext) in enumerate(ls):
            if not ext > min_line_fraction * extent:
                raise DegenerateGeometryError(
                    f"characteristic_line: line {'AB'[k]} ({idx[k].tolist()}) is too short in the "
                    f"{name} set ({ext:.3g} against the set's extent {extent:.3g}, ratio "
                    f"{ext / extent:.3g} < min_line_fraction={min_line_fraction:g}); pick points "
                    "farther apart"
                )
        va, vb = ls[0][1], ls[1][1]
        sine = _norm(_cross(va, vb)) / (_norm(va) * _norm(vb))
        if not sine > parallel_tol:
            raise DegenerateGeometryError(
                f"characteristic_line: lines A {idx[0].tolist()} and B {idx[1].tolist()} are "
                f"parallel in the {name} set (sine of their angle {sine:.3g} <= parallel_tol="
                f"{parallel_tol:g}); the rotation about them is unobservable; choose lines that "
                "cross at a large angle"
            )
    (ca_s, va_s, _), (cb_s, vb_s, _) = src
    (ca_t, va_t, _), (cb_t, vb_t, _) = tgt

    steps: list[CoincidenceStep] = []
    total = np.eye(4)
    pts = np.array([ca_s, ca_s + va_s, cb_s, cb_s + vb_s])  # tracked line features of M_k

    def apply_step(k: int, line: str, axis: Array, center: Array, theta: float) -> None:
        nonlocal total, pts
        m, alpha, beta = step_matrix(center, axis, theta)
        total = m @ total
        pts = pts @ m[:3, :3].T + m[:3, 3]
        m_user = m.copy()  # T(ca) m T(-ca): the same step in the caller's coordinates
        m_user[:3, 3] += ca - m[:3, :3] @ ca
        steps.append(
            CoincidenceStep(
                index=k, line=line, center=center + ca, axis=axis.copy(), alpha=alpha,
                beta=beta, theta=theta, matrix=m_user,
            )
        )

    # Step 1: A onto A' (eqs. 1-9).
    axis, center, theta = _align_step(va_s, va_t, ca_s, None)
    apply_step(1, "A", axis, center, theta)
    # Step 2: B of M1 onto B' (eq. 10); in the anti-parallel case turn about A' (keeps A || A').
    vb1 = pts[3] - pts[2]
    axis, center, theta = _align_step(vb1, vb_t, pts[2].copy(), va_t)
    apply_step(2, "B", axis, center, theta)
    # Step 3: about line B of M2 by the angle between A and A' seen along B (eq. 11).
    va2 = pts[1] - pts[0]
    bhat = (pts[3] - pts[2]) / _norm(pts[3] - pts[2])
    pa = va2 - (va2 @ bhat) * bhat
    pt = va_t - (va_t @ bhat) * bhat
    phi = math.atan2(float(_cross(pa, pt) @ bhat), float(pa @ pt))  # turn of pa onto pt about +B
    axis3 = (pts[3] - pts[2]) * (-1.0 if phi > 0 else 1.0)
    apply_step(3, "A", axis3, pts[2].copy(), abs(phi))

    r = total[:3, :3]
    # Eq. (12): the translation that makes the line centres coincide.
    if translation_from == "line_a":
        c_src, c_tgt = ca_s, ca_t
    elif translation_from == "lines":
        c_src, c_tgt = 0.5 * (ca_s + cb_s), 0.5 * (ca_t + cb_t)
    else:
        c_src, c_tgt = np.zeros(3), np.zeros(3)
    t = (c_tgt + cb) - r @ (c_src + ca)
    return r, t, {"steps": tuple(steps), "lines": tuple(tuple(i.tolist()) for i in idx),
                  "translation_from": translation_from}


def coincidence_table(steps: Sequence[CoincidenceStep], *, length_scale: float = 1e3) -> str:
    """Format the coincidence parameters like the paper's Table 1 (mm and degrees).

    Args:
        steps: ``Registration.details["steps"]`` of a ``characteristic_line`` registration.
        length_scale: factor from the input's length unit to mm (1e3 for metres). The axis
            vectors of steps 1-2 carry a squared length (``C = A' x A``) and are scaled by its
            square.
    """
    lines = [
        f"{'step':>4} {'line':>4} {'a (mm^k)':>13} {'b (mm^k)':>13} {'c (mm^k)':>13} "
        f"{'alpha (deg)':>12} {'beta (deg)':>11} {'theta (deg)':>12}"
    ]
    for s in steps:
        f = length_scale**2 if s.index < 3 else length_scale
        a, b, c = s.axis * f
        lines.append(
            f"{s.index:>4} {s.line:>4} {a:>13.5g} {b:>13.5g} {c:>13.5g} "
            f"{np.degrees(s.alpha):>12.4f} {np.degrees(s.beta):>11.4f} {np.degrees(s.theta):>12.4f}"
        )
    lines.append("(a, b, c): mm^2 for steps 1-2 (C = A' x A), mm for step 3 (the vector of line B)")
    return "\n".join(lines)
