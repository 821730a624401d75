"""Characteristic-line coincidence registration (Liu et al., Sensors 2016, section 3.1).

Liu, Zhang, Qu & Shi, Sensors 2016, 16, 239, equations (1) to (12).

Two characteristic lines ``A`` and ``B`` are built in the source cloud ``M`` and the same lines
``A'``, ``B'`` in the target cloud ``N`` (:mod:`calib.registration.charline_lines`). Three
coincidence steps rotate ``M``, each one the paper's eq. (8)
(:mod:`calib.registration.charline_equations`):

1. about the axis ``C1`` perpendicular to ``A`` and ``A'`` through the centre of ``A`` by the
   angle between them, so that ``A || A'`` (cloud ``M1``; eqs. 1-9);
2. the same for ``B`` of ``M1`` and ``B'`` (cloud ``M2``; eq. 10);
3. about line ``B`` of ``M2`` (now parallel to ``B'``) by the angle that brings ``A`` parallel
   to ``A'`` again (cloud ``M3``; eq. 11).

Eq. (12) composes ``Trt3 Trt2 Trt1`` and adds the translation ``Tr`` that makes the line
centres coincide.

Departures, each needed for a correct answer in general position and each reducing to the paper
in its setting:

* ``theta`` is ``atan2(|A x A'|, A.A')`` (same value as the paper's ``arccos``, accurate near 0
  and 180 deg).
* Step 3 uses the angle between the projections of ``A`` and ``A'`` onto the plane perpendicular
  to ``B``; the paper's lines are perpendicular cube diagonals, where this is the plain angle.
* Singular cases: an axis along X takes ``alpha = 0``; lines already parallel take
  ``theta = 0``; anti-parallel lines turn by 180 deg about an axis perpendicular to the line (for
  ``B``: the part of ``A'`` perpendicular to ``B``, so ``A`` stays parallel to ``A'``).
* The translation uses the mean of the centres of all characteristic lines by default
  (``translation_from="lines"``); ``"line_a"`` is the paper's literal choice (centres of A, A').
* The arithmetic runs on centred coordinates (the parameters are reported in the caller's frame).

Arithmetic: the single-vector chain of the steps (axes, angles, lines moved by eq. 9) runs on
3-tuples of floats (:data:`~calib.registration._vec.Vec3`), each eq. (8) factor applied in its
plane (:class:`~calib.registration.charline_equations.Turn`); numpy's per-call cost on a
3-vector (about a microsecond) is many times that arithmetic. Eq. (12)'s rotation is the unit
vectors carried through the three steps in turn; the three 4x4 ``Trt`` of the report
(:class:`CoincidenceSteps`) are built only when read. Fitted lines are numpy fits of both
clouds at once.

Check against the paper: eqs. (2)-(3) applied to the axis vectors printed in Table 1 give the
printed alpha and beta; the paper prints their magnitudes (signed here, ``alpha = atan2(b, c)``,
``beta = atan2(a, sqrt(b^2 + c^2))``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from calib import transforms as tf
from calib.errors import InvalidInputError
from calib.registration._vec import Vec3, add, dot, norm, scale, sub, vec3
from calib.registration.charline_equations import Turn, step_matrix, turn
from calib.registration.charline_lines import (
    check_lines,
    default_lines,
    line_features,
    parse_lines,
)
from calib.units import to_deg

__all__ = [
    "CoincidenceStep",
    "CoincidenceSteps",
    "coincidence_table",
    "default_lines",
    "solve",
    "step_matrix",
]

Array = NDArray[np.float64]

_TRANSLATION_FROM = ("lines", "line_a", "centroid")


class CoincidenceStep(NamedTuple):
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


class _Step(NamedTuple):
    """One step in centred source coordinates: eq. (8) about ``axis`` through ``center``."""

    center: Vec3
    axis: Vec3
    theta: float
    turn: Turn


def _step(center: Vec3, axis: Vec3, theta: float) -> _Step:
    """Eq. (8) about ``axis`` through ``center`` (:func:`step_matrix`)."""
    return _Step(center, axis, theta, Turn.about(axis, theta))


def _step1(center_a: Vec3, a: Vec3, a_t: Vec3) -> _Step:
    """Step 1 (eqs. 1-9): turn ``A`` onto ``A'`` about ``C1 = A' x A`` through A's centre."""
    axis, theta = turn(a, a_t)
    return _step(center_a, axis, theta)


def _step2(center_b1: Vec3, b1: Vec3, b_t: Vec3, a_t: Vec3) -> _Step:
    """Step 2 (eq. 10): turn ``B`` of ``M1`` onto ``B'`` about ``C2 = B' x B`` through its centre.

    If ``B`` and ``B'`` are anti-parallel the half turn is about the part of ``A'``
    perpendicular to ``B``, so that ``A`` (already parallel to ``A'``) stays parallel to it.
    """
    axis, theta = turn(b1, b_t, prefer=a_t)
    return _step(center_b1, axis, theta)


def _step3(center_b2: Vec3, a2: Vec3, b2: Vec3, a_t: Vec3) -> _Step:
    """Step 3 (eq. 11): turn about line ``B`` of ``M2`` until ``A`` is parallel to ``A'``.

    The angle is ``phi`` between the projections ``p``, ``p'`` of ``A`` and ``A'`` on the plane
    perpendicular to ``B``: ``phi = atan2((p x p') . B_hat, p . p')``, the right-handed turn of
    ``p`` onto ``p'`` about ``+B``. The parts along ``B_hat`` drop out of the triple product,
    ``(p x p') . B_hat = (A x A') . B_hat``, and ``p . p' = A . A' - (A . B_hat)(A' . B_hat)``.
    The printed ``Rz`` turns by ``-theta``, so the axis is ``-B`` with ``theta = phi`` for
    ``phi > 0`` and ``+B`` with ``theta = -phi`` otherwise.
    """
    b_hat = scale(1.0 / norm(b2), b2)
    p_dot_p_t = dot(a2, a_t) - dot(a2, b_hat) * dot(a_t, b_hat)
    phi = math.atan2(dot(tf.cross_terms(a2, a_t), b_hat), p_dot_p_t)
    return _step(center_b2, scale(-1.0, b2) if phi > 0 else b2, abs(phi))


def _matched_centers(centers: list[list[Vec3]], how: str) -> tuple[Vec3, Vec3]:
    """The centres (source, target) that eq. (12)'s translation makes coincide (centred)."""
    (a, b), (a_t, b_t) = centers
    if how == "line_a":  # the paper: the centres of A and A'
        return a, a_t
    if how == "lines":  # the mean of both lines' centres
        return scale(0.5, add(a, b)), scale(0.5, add(a_t, b_t))
    return (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)  # "centroid": the centroids themselves


def _step_matrix(step: _Step, ca: Vec3) -> list[float]:
    """``Trt = [R, c - R c; 0, 1]`` of one step in the caller's frame, its 16 entries row-major.

    Eq. (8)'s rotation ``R`` (its columns, :meth:`Turn.columns`) and the translation of eqs.
    (1) and (7) around it (:func:`step_translation`) with the axis point ``c = center + ca``.
    (Flat lists of floats: numpy reads them several times faster than nested ones.)
    """
    c = add(step.center, ca)
    t = sub(c, step.turn.rotate(c))
    (r00, r10, r20), (r01, r11, r21), (r02, r12, r22) = step.turn.columns()
    return [r00, r01, r02, t[0], r10, r11, r12, t[1], r20, r21, r22, t[2], 0.0, 0.0, 0.0, 1.0]


class CoincidenceSteps(Sequence[CoincidenceStep]):
    """The three steps' parameters (:class:`CoincidenceStep`), worked out when first read.

    A read-only sequence of three, as ``details["steps"]`` of a registration: building the
    three 4x4 ``Trt`` and their arrays costs about a tenth of a registration, and a Monte
    Carlo study that makes thousands of registrations never reads them.

    Args:
        steps: the steps in centred source coordinates.
        ca: the source centroid (the caller's frame is ``centred + ca``).
    """

    def __init__(self, steps: tuple[_Step, _Step, _Step], ca: Vec3) -> None:
        self._steps = steps
        self._ca = ca
        self._table: tuple[CoincidenceStep, ...] | None = None

    def _rows(self) -> tuple[CoincidenceStep, ...]:
        if self._table is None:
            ca = self._ca
            flat = [x for s in self._steps for x in _step_matrix(s, ca)]
            matrices = np.array(flat).reshape(3, 4, 4)
            centers = np.array([add(s.center, ca) for s in self._steps])
            self._table = tuple(
                CoincidenceStep(
                    index=k + 1,
                    line="ABA"[k],
                    center=centers[k],
                    axis=np.array(s.axis),
                    alpha=s.turn.alpha,
                    beta=s.turn.beta,
                    theta=s.theta,
                    matrix=matrices[k],
                )
                for k, s in enumerate(self._steps)
            )
        return self._table

    def __getitem__(self, k):  # type: ignore[override]  # int or slice, as a tuple's
        return self._rows()[k]

    def __len__(self) -> int:
        return 3

    def __repr__(self) -> str:
        return repr(self._rows())


_UNIT_VECTORS: tuple[Vec3, Vec3, Vec3] = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))


def _composed(steps: tuple[_Step, _Step, _Step]) -> tuple[Vec3, Vec3, Vec3]:
    """Eq. (12)'s rotation ``Trt3 Trt2 Trt1`` as its columns: X, Y, Z carried through the steps."""
    t1, t2, t3 = (s.turn for s in steps)
    x, y, z = (t3.rotate(t2.rotate(t1.rotate(e))) for e in _UNIT_VECTORS)
    return x, y, z


def _apply(columns: tuple[Vec3, Vec3, Vec3], v: Vec3) -> Vec3:
    """The rotation with these columns applied to ``v``."""
    (r00, r10, r20), (r01, r11, r21), (r02, r12, r22) = columns
    x, y, z = v
    return (
        r00 * x + r01 * y + r02 * z,
        r10 * x + r11 * y + r12 * z,
        r20 * x + r21 * y + r22 * z,
    )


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
    frame: Array | None = None,
    sum_sq: float | None = None,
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
        frame: passed to :func:`default_lines` (``register`` gives the cross-covariance's
            ``U``); unused when ``lines`` is given.
        sum_sq: ``float(np.vdot(a_c, a_c))`` if already known (``register`` passes
            ``Geometry.sa``); computed when None.

    Returns:
        ``(R, t, details)`` with ``T_target_source = [R, t]``; ``details["steps"]`` is the
        sequence of three :class:`CoincidenceStep` (:class:`CoincidenceSteps`),
        ``details["lines"]`` the lines' point indices.

    Raises:
        ValueError: bad ``lines`` or ``translation_from``.
        DegenerateGeometryError: lines parallel or too short.
    """
    if translation_from not in _TRANSLATION_FROM:
        raise InvalidInputError(
            f"translation_from: expected 'lines', 'line_a' or 'centroid', got {translation_from!r}"
        )
    if lines is None:
        idx = [list(pair) for pair in default_lines(a_c, frame)]
    else:
        idx = parse_lines(lines, len(a))
    lines_ = line_features(a_c, b_c, idx)
    check_lines(
        idx,
        lines_,
        a_c,
        min_line_fraction=min_line_fraction,
        parallel_tol=parallel_tol,
        sum_sq=sum_sq,
    )
    (a, b), (a_t, b_t) = lines_.vectors  # A, B in M and A', B' in N
    center_a, center_b = lines_.centers[0]
    step1 = _step1(center_a, a, a_t)
    # Eq. (9) moves the lines to M1: their vectors turn, B's centre turns about A's.
    a1, b1 = step1.turn.rotate(a), step1.turn.rotate(b)
    center_b1 = add(center_a, step1.turn.rotate(sub(center_b, center_a)))
    step2 = _step2(center_b1, b1, b_t, a_t)
    # Eq. (9) to M2: the vectors turn again; B's centre is on step 2's axis and stays.
    a2, b2 = step2.turn.rotate(a1), step2.turn.rotate(b1)
    step3 = _step3(center_b1, a2, b2, a_t)
    steps = (step1, step2, step3)
    # Eq. (12): Trt = Trt3 Trt2 Trt1 + Tr, the translation bringing the source's line centre
    # (after the rotation) onto the target's, in the caller's frame: t = (c' + cb) - R (c + ca).
    columns = _composed(steps)
    ca_, cb_ = vec3(ca), vec3(cb)
    c_source, c_target = _matched_centers(lines_.centers, translation_from)
    t = sub(add(cb_, c_target), _apply(columns, add(ca_, c_source)))
    r = np.array(columns).T
    details = {
        "steps": CoincidenceSteps(steps, ca_),
        "lines": (tuple(idx[0]), tuple(idx[1])),
        "translation_from": translation_from,
    }
    return r, np.array(t), details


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
            f"{to_deg(s.alpha):>12.4f} {to_deg(s.beta):>11.4f} {to_deg(s.theta):>12.4f}"
        )
    lines.append("(a, b, c): mm^2 for steps 1-2 (C = A' x A), mm for step 3 (the vector of line B)")
    return "\n".join(lines)
