"""The characteristic lines of Liu et al. (Sensors 2016, section 3.1): choice, parsing, checks.

The paper builds two characteristic lines ``A`` (points ``A1``, ``A2``) and ``B`` (``B1``,
``B2``) in the source cloud ``M`` and the same lines ``A'``, ``B'`` in the target cloud ``N``
(its Figure 2; for its cube, two space diagonals). This module picks those lines when the caller
does not (:func:`default_lines`), reads and checks the caller's choice (:func:`parse_lines`),
measures the lines in both clouds at once (:func:`line_features`) and rejects lines that are too
short or too close to parallel for the coincidence steps (:func:`check_lines`). Lengths are in
the input's unit.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from calib import transforms as tf
from calib.errors import CalibError, InvalidInputError
from calib.registration._vec import Vec3, add, norm, scale, sub
from calib.registration.errors import DegenerateGeometryError

__all__ = ["Lines", "check_lines", "default_lines", "line_features", "parse_lines"]

Array = NDArray[np.float64]

# 13 directions of the principal frame (3 axes, 6 face diagonals, 4 space diagonals) in both
# senses, as the columns of a (3, 26) matrix.
_DIRECTIONS = np.array([v for v in np.ndindex(3, 3, 3) if v > (1, 1, 1)], dtype=np.float64).T - 1.0
_DIRECTIONS = np.concatenate([_DIRECTIONS, -_DIRECTIONS], axis=1)
# Two pairs whose lengths (or extents across A) agree within this relative margin are a tie.
_TIE = 1.0 - 1e-9


class Lines(NamedTuple):
    """The two characteristic lines A and B in the source and the target set (centred).

    Each field is indexed ``[set][line]``: set 0 the source, 1 the target; line 0 is A, 1 is B.
    Vectors are :data:`~calib.registration._vec.Vec3` tuples, lengths in the input's unit.

    Attributes:
        centers: the lines' centre points (the paper's ``(a0, b0, c0)`` of eq. (1)).
        vectors: from each line's first to its last point; for a fitted line the principal
            direction scaled to the points' extent along it.
        extents: the points' extent along each line (for a point pair, its length).
    """

    centers: list[list[Vec3]]
    vectors: list[list[Vec3]]
    extents: list[list[float]]


def default_lines(
    a_c: Array, frame: Array | None = None
) -> tuple[tuple[int, int], tuple[int, int]]:
    """The two characteristic lines chosen from the point set's extent.

    Candidates are the extreme points of the centred set along 13 directions of its principal
    frame (3 axes, 6 face diagonals, 4 space diagonals, both senses: for a cube these are its
    corners and edge/face extremes). Line A is the longest candidate pair (a diagonal of the
    cloud); line B the pair maximising ``|B x A_hat|``, the extent across A (another diagonal), so
    the two lines are long and far from parallel, as the paper's cube diagonals are.

    The principal frame is the eigenvector basis of the 3x3 scatter ``S = A^T A`` (the right
    singular vectors of the centred set up to sign and order, neither of which changes the set
    of 26 signed directions, so the candidates follow the cloud through any rigid motion), or
    ``frame`` if given: ``register`` passes the left singular vectors ``U`` of the
    cross-covariance ``H = A^T B = U S V^T`` it has already decomposed; ``H H^T = S^2`` for
    noise-free data, so ``U`` is the same principal frame, and with noise it stays a frame that
    moves with the source cloud (the choice remains rotation-equivariant). The extreme point
    along each direction is numpy's first ``argmax``. Pairs whose length (or extent across A)
    is within ``1e-9`` relative of the best are equivalent: then the longer pair, then the first
    in index order wins, so near-ties (a cube's four equal diagonals) are decided by indices,
    not by rounding, and the choice does not depend on the unit. (Measurement noise above that
    tolerance decides which two of a cube's four space diagonals are taken; they are always two
    of them.)

    Args:
        a_c: ``(N, 3)`` centred source points.
        frame: optional ``(3, 3)`` orthonormal frame (columns) used instead of the scatter's
            eigenvectors.

    Returns:
        ``((i, j), (k, l))``: the point indices of lines A and B, each pair in increasing order.
    """
    basis = np.linalg.eigh(a_c.T @ a_c)[1] if frame is None else frame
    directions = basis @ _DIRECTIONS  # (3, 26)
    # The projections a_c @ directions, computed transposed, (26, N): each direction's row is
    # contiguous for its argmax (the same products, several times faster for large N).
    candidates = sorted(set((directions.T @ a_c.T).argmax(axis=1).tolist()))
    iu, ju = _pairs(len(candidates))
    p = a_c.take(candidates, axis=0)
    diff = p.take(ju, axis=0) - p.take(iu, axis=0)  # (P, 3): from candidate i to j (i < j)
    length2 = (diff * diff).sum(axis=1)
    first = int((length2 >= _TIE * float(length2.max())).argmax())  # A: the first of the longest
    along = diff @ (diff[first] / math.sqrt(length2[first]))
    across = length2 - along * along  # squared extent across A
    # B: among the pairs (nearly) widest across A, the first (nearly) longest. If none is, the
    # candidates are collinear up to rounding, and pair 0 is taken (argmax of all False).
    score = np.where(across >= _TIE * float(across.max()), length2, -1.0)
    best = int((score >= _TIE * float(score.max())).argmax())
    return (
        (candidates[iu[first]], candidates[ju[first]]),
        (candidates[iu[best]], candidates[ju[best]]),
    )


@functools.cache
def _pairs(m: int) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """The pairs ``(i < j)`` of ``m`` candidates (upper triangle, row-major), cached by ``m``."""
    return np.triu_indices(m, 1)


def parse_lines(lines: Any, n: int) -> list[list[int]]:
    """The two lines' point indices, checked, negative ones counted from the end (``i + n``).

    Each line is read through ``np.asarray(line).reshape(-1)`` (tuples, lists, numpy arrays,
    nested lists, ...); whole floats are accepted as their integers.

    Args:
        lines: two index sequences (pairs, or longer for fitted lines).
        n: the number of points.

    Raises:
        ValueError: not two sequences of whole numbers, a line of fewer than two distinct
            points, or an index out of range.
    """
    try:
        out = [_index_list(k, line) for k, line in enumerate(lines)]
    except _FractionalIndexError as exc:
        raise InvalidInputError(str(exc)) from None
    except (TypeError, ValueError, OverflowError):
        raise InvalidInputError(
            "lines: expected two sequences of point indices, e.g. ((0, 7), (3, 4)) for two "
            f"point pairs or longer index lists for fitted lines; got {lines!r}"
        ) from None
    if len(out) != 2:
        raise InvalidInputError(f"lines: expected exactly two characteristic lines, got {len(out)}")
    for k, idx in enumerate(out):
        if len(idx) < 2:
            raise InvalidInputError(
                f"lines[{k}]: needs at least 2 distinct point indices, got {idx}"
            )
        if any(i < -n or i >= n for i in idx):
            raise InvalidInputError(f"lines[{k}]: indices {idx} out of range for {n} points")
        out[k] = [i + n if i < 0 else i for i in idx]
        if len(set(out[k])) != len(idx):  # after the wrap: -1 and n - 1 are one point
            raise InvalidInputError(
                f"lines[{k}]: needs at least 2 distinct point indices, got {idx}"
                + ("" if len(set(idx)) != len(idx) else f" (the points {out[k]} for {n} points)")
            )
    return out


def _index_list(k: int, line: Any) -> list[int]:
    """One line's indices as Python ints: integers, or floats with no fractional part.

    Raises:
        _FractionalIndexError: fractional or non-finite values (named, with the line's number).
        TypeError, ValueError, OverflowError: what numpy raises for unreadable input.
    """
    arr = np.asarray(line).reshape(-1)
    if arr.dtype == np.bool_:
        raise _FractionalIndexError(
            f"lines[{k}]: point indices must be whole numbers, got the booleans {arr.tolist()}"
        )
    if not (np.issubdtype(arr.dtype, np.integer) or np.issubdtype(arr.dtype, np.floating)):
        arr = np.asarray(line, dtype=np.int64).reshape(-1)  # numpy decides (or raises)
    elif np.issubdtype(arr.dtype, np.floating) and not np.all(
        np.isfinite(arr) & (arr == np.round(arr))
    ):
        raise _FractionalIndexError(
            f"lines[{k}]: point indices must be whole numbers, got {arr.tolist()}"
        )
    return [int(i) for i in arr.tolist()]


class _FractionalIndexError(CalibError, ValueError):
    """A line's indices are numbers but not whole ones (its message is the user's)."""


def line_features(a_c: Array, b_c: Array, idx: Sequence[Sequence[int]]) -> Lines:
    """Centres, vectors and extents of the two lines ``idx`` in the source and target sets.

    Two indices: the segment ``p[i1] - p[i0]`` (the paper's line through two points) with its
    centre. More: the least-squares line (centroid and principal direction), oriented from the
    first to the last point, with vector length equal to the points' extent along it, fitted in
    both sets at once.

    Args:
        a_c: ``(N, 3)`` the centred source set.
        b_c: ``(N, 3)`` the centred target set.
        idx: the two lines' point indices (checked by :func:`parse_lines`).
    """
    if len(idx[0]) == 2 and len(idx[1]) == 2:  # point pairs (the paper's and the default lines)
        four = [*idx[0], *idx[1]]
        ends = [p.take(four, axis=0).tolist() for p in (a_c, b_c)]  # A1, A2, B1, B2 per set
        per_set = [[_segment(e[0], e[1]), _segment(e[2], e[3])] for e in ends]
    else:
        per_line = [
            [_segment(*p[i].tolist()) for p in (a_c, b_c)]
            if len(i) == 2
            else _fitted(np.array((a_c[i], b_c[i])))
            for i in idx
        ]
        per_set = [[per_line[0][j], per_line[1][j]] for j in (0, 1)]  # [set][line]
    (a, b), (a_t, b_t) = per_set
    return Lines(
        [[a[0], b[0]], [a_t[0], b_t[0]]],
        [[a[1], b[1]], [a_t[1], b_t[1]]],
        [[a[2], b[2]], [a_t[2], b_t[2]]],
    )


def _segment(p0: Vec3, p1: Vec3) -> tuple[Vec3, Vec3, float]:
    """``(center, vector, extent)`` of the segment from ``p0`` to ``p1``."""
    vector = sub(p1, p0)
    return scale(0.5, add(p0, p1)), vector, norm(vector)


def _fitted(p: Array) -> list[tuple[Vec3, Vec3, float]]:
    """``(center, vector, extent)`` of the least-squares line through ``p[k]`` for each set ``k``.

    Args:
        p: ``(K, M, 3)`` the line's ``M >= 3`` points in each of ``K`` sets.
    """
    center = p.mean(axis=1)
    q = p - center[:, None]
    direction = np.linalg.svd(q, full_matrices=False)[2][:, 0]
    backwards = ((p[:, -1] - p[:, 0]) * direction).sum(axis=-1) < 0
    direction = np.where(backwards[:, None], -direction, direction)
    along = (q * direction[:, None]).sum(axis=-1)
    extent = along.max(axis=-1) - along.min(axis=-1)
    vector = direction * extent[:, None]
    return [
        (tuple(c), tuple(v), e)
        for c, v, e in zip(center.tolist(), vector.tolist(), extent.tolist(), strict=True)
    ]


def check_lines(
    idx: list[list[int]],
    lines: Lines,
    a_c: Array,
    *,
    min_line_fraction: float,
    parallel_tol: float,
    sum_sq: float | None = None,
) -> None:
    """Reject lines too short or too close to parallel: source A, B, their angle, then target.

    A line is too short if its extent is not above ``min_line_fraction`` times the source set's
    extent ``2 max_i |a_i|``; the pair is parallel if the sine of its angle,
    ``|A x B| / (|A| |B|)``, is not above ``parallel_tol`` (then the rotation about the lines,
    step 3, is unobservable).

    Args:
        idx: the lines' point indices (for the messages).
        lines: lines A and B in the source and the target set (:func:`line_features` of both).
        a_c: ``(N, 3)`` centred source points.
        min_line_fraction: see above.
        parallel_tol: see above.
        sum_sq: ``sum_i |a_i|^2`` if known (computed when None).

    Raises:
        DegenerateGeometryError: the first failing check, naming the line and the set.
    """
    # The set's extent is at most 2 sqrt(sum_i |a_i|^2): a line longer than min_line_fraction
    # times that bound (the usual case) passes without computing the extent itself.
    if sum_sq is None:
        sum_sq = float(np.vdot(a_c, a_c))
    bound = min_line_fraction * 2.0 * math.sqrt(sum_sq)
    sines = [
        norm(tf.cross_terms(line_a, line_b)) / (norm(line_a) * norm(line_b))
        for line_a, line_b in lines.vectors
    ]
    extent = None
    for name, extents, sine in zip(("source", "target"), lines.extents, sines, strict=True):
        for k, line_extent in enumerate(extents):
            if line_extent > bound:
                continue
            if extent is None:
                extent = 2.0 * math.sqrt(float((a_c * a_c).sum(axis=1).max()))
            if not line_extent > min_line_fraction * extent:
                raise DegenerateGeometryError(
                    f"characteristic_line: line {'AB'[k]} ({idx[k]}) is too short in the "
                    f"{name} set ({line_extent:.3g} against the set's extent {extent:.3g}, ratio "
                    f"{line_extent / extent:.3g} < min_line_fraction={min_line_fraction:g}); "
                    "pick points farther apart"
                )
        if not sine > parallel_tol:
            raise DegenerateGeometryError(
                f"characteristic_line: lines A {idx[0]} and B {idx[1]} are "
                f"parallel in the {name} set (sine of their angle {sine:.3g} <= parallel_tol="
                f"{parallel_tol:g}); the rotation about them is unobservable; choose lines that "
                "cross at a large angle"
            )
