"""ISO 9283 pose accuracy and pose repeatability from measured positions (pure numpy).

ISO 9283:1998 (Manipulating industrial robots - Performance criteria and related test methods),
clauses 6.2 (test poses) and 7.2-7.3 (pose accuracy and repeatability, position part).

Test poses. A cube of edge ``L`` sits in the most used part of the workspace; the test plane is
one of its diagonal planes, a rectangle ``C1 C2 C3 C4`` (two opposite cube edges). ``P1`` is the
cube centre (the rectangle's centre); ``P2 .. P5`` lie on the rectangle's diagonals at 10 % of
the diagonal's length from the corners::

    P_k = C_k + 0.1 (C_k' - C_k) = C_k + 0.2 (P1 - C_k),   k = 1..4 (C_k' opposite corner)

The robot visits ``P1 -> P2 -> P3 -> P4 -> P5`` in this order, ``n`` cycles (30 in the
standard), each pose approached from the previous one (unidirectional).

Characteristics of one pose, from attained positions ``x_j`` (``j = 1..n``) and the commanded
position ``x_c``::

    barycentre   x_bar = mean_j x_j
    AP_P = |x_bar - x_c|, (AP_x, AP_y, AP_z) = x_bar - x_c                (clause 7.2.1)
    l_j  = |x_j - x_bar|,  RP = l_bar + 3 S_l,
    S_l  = sqrt(sum_j (l_j - l_bar)^2 / (n - 1))                          (clause 7.2.2)

All positions in one frame (any), metres. The module works on real measurements as well as on
simulated ones.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from calib.errors import CalibError
from calib.units import MM_PER_M

__all__ = [
    "ISO_CYCLES",
    "ISO_POINT_NAMES",
    "ISO9283Error",
    "PoseCharacteristics",
    "cube_test_points",
    "evaluate",
    "pose_accuracy",
    "pose_repeatability",
]

Array = NDArray[np.float64]

#: Number of cycles ISO 9283 prescribes for the pose characteristics.
ISO_CYCLES = 30
#: Names of the five test poses, in the order visited.
ISO_POINT_NAMES: tuple[str, ...] = ("P1", "P2", "P3", "P4", "P5")
#: Distance of P2..P5 from the corners, as a fraction of the diagonal (ISO 9283, 6.2.3).
CORNER_FRACTION = 0.1

# Corners of the diagonal plane C1 C2 C3 C4 in unit-cube coordinates: the plane through the
# cube edges {y = 0, z = 0} and {y = 1, z = 1}, walked around so consecutive corners share an
# edge of the rectangle.
_UNIT_CORNERS = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 1.0], [0.0, 1.0, 1.0]])


class ISO9283Error(CalibError, ValueError):
    """Bad input to an ISO 9283 evaluation (shape, NaN, too few cycles)."""


def _points(value: ArrayLike, name: str, ndim: int) -> Array:
    a = np.asarray(value, dtype=np.float64)
    if a.ndim != ndim or a.shape[-1] != 3:
        raise ISO9283Error(f"{name} must have {ndim} dimensions ending in 3 (m), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ISO9283Error(f"{name} contains NaN or inf")
    return a


def cube_test_points(centre: ArrayLike, edge: float, rotation: ArrayLike | None = None) -> Array:
    """The five ISO 9283 test positions ``P1 .. P5`` of a cube.

    Args:
        centre: ``(3,)`` the cube centre (``P1``), m, in the frame of the result.
        edge: the cube's edge ``L``, m (> 0).
        rotation: ``(3, 3)`` orientation of the cube's edges in that frame; default the frame's
            axes. The test plane is the diagonal plane through the cube edges
            ``{y = 0, z = 0}`` and ``{y = L, z = L}`` of the cube's own axes; rotate the cube
            to use another diagonal plane.

    Returns:
        ``(5, 3)`` positions ``P1 .. P5``, m.

    Raises:
        ISO9283Error: bad centre, edge or rotation.
    """
    c = _points(centre, "centre", 1)
    if not (np.isfinite(edge) and edge > 0):
        raise ISO9283Error(f"edge must be a positive length in m, got {edge!r}")
    r = np.eye(3) if rotation is None else np.asarray(rotation, dtype=np.float64)
    if r.shape != (3, 3) or not np.allclose(r.T @ r, np.eye(3), atol=1e-9) or np.linalg.det(r) < 0:
        raise ISO9283Error("rotation must be a (3, 3) rotation matrix")
    corners = (_UNIT_CORNERS - 0.5) * float(edge)
    inner = (1.0 - 2.0 * CORNER_FRACTION) * corners  # C_k + 0.2 (P1 - C_k), P1 at 0
    local = np.vstack([np.zeros(3), inner])
    return c + local @ r.T


def pose_accuracy(attained: ArrayLike, commanded: ArrayLike) -> tuple[float, Array]:
    """ISO 9283 position accuracy ``AP_P`` and ``(AP_x, AP_y, AP_z)`` of one pose.

    Args:
        attained: ``(n, 3)`` attained positions of the ``n`` cycles, m.
        commanded: ``(3,)`` commanded position, m, same frame.

    Returns:
        ``(AP_P, (3,) AP_xyz)``: distance from the commanded position to the barycentre, and the
        barycentre minus the commanded position per axis, m.
    """
    x = _points(attained, "attained", 2)
    xc = _points(commanded, "commanded", 1)
    ap_xyz = x.mean(axis=0) - xc
    return float(np.linalg.norm(ap_xyz)), ap_xyz


def pose_repeatability(attained: ArrayLike) -> float:
    """ISO 9283 position repeatability ``RP = l_bar + 3 S_l`` of one pose, m.

    Args:
        attained: ``(n, 3)`` attained positions of the ``n >= 2`` cycles, m.

    Raises:
        ISO9283Error: fewer than two cycles (``S_l`` undefined) or bad values.
    """
    x = _points(attained, "attained", 2)
    if x.shape[0] < 2:
        raise ISO9283Error(f"attained needs at least 2 cycles for S_l, got {x.shape[0]}")
    dist = np.linalg.norm(x - x.mean(axis=0), axis=1)
    return float(dist.mean() + 3.0 * dist.std(ddof=1))


@dataclass(frozen=True)
class PoseCharacteristics:
    """ISO 9283 position accuracy and repeatability of each test pose.

    Attributes:
        names: pose names (``P1 .. P5`` for the cube test).
        ap_m: ``(k,)`` ``AP_P`` per pose, m.
        ap_xyz_m: ``(k, 3)`` ``(AP_x, AP_y, AP_z)`` per pose, m.
        rp_m: ``(k,)`` ``RP`` per pose, m.
        barycentre_m: ``(k, 3)`` barycentre of the attained positions, m.
        n_cycles: cycles evaluated.
        warnings: anything that makes the figures differ from a standard test (fewer than
            :data:`ISO_CYCLES` cycles).
    """

    names: tuple[str, ...]
    ap_m: Array
    ap_xyz_m: Array
    rp_m: Array
    barycentre_m: Array
    n_cycles: int
    warnings: tuple[str, ...] = field(default=())

    def summary_mm(self) -> str:
        """The characteristics as a text table, mm."""
        lines = [
            f"ISO 9283 pose characteristics over {self.n_cycles} cycles (mm)",
            f"{'pose':>4} {'AP':>8} {'APx':>8} {'APy':>8} {'APz':>8} {'RP':>8}",
        ]
        for k, name in enumerate(self.names):
            ax, ay, az = self.ap_xyz_m[k] * MM_PER_M
            lines.append(
                f"{name:>4} {self.ap_m[k] * MM_PER_M:>8.4f} {ax:>8.4f} {ay:>8.4f} {az:>8.4f} "
                f"{self.rp_m[k] * MM_PER_M:>8.4f}"
            )
        lines.extend(f"warning: {w}" for w in self.warnings)
        return "\n".join(lines)


def evaluate(
    attained: ArrayLike, commanded: ArrayLike, names: tuple[str, ...] | None = None
) -> PoseCharacteristics:
    """ISO 9283 ``AP`` and ``RP`` of every pose from ``n`` cycles of measured positions.

    Args:
        attained: ``(n, k, 3)`` attained position of pose ``k`` in cycle ``n``, m.
        commanded: ``(k, 3)`` commanded positions, m, same frame.
        names: ``k`` pose names; default ``P1 .. Pk``.

    Returns:
        The per-pose characteristics; a warning when ``n`` is not :data:`ISO_CYCLES`.

    Raises:
        ISO9283Error: shapes that do not match, fewer than 2 cycles, NaN.
    """
    x = _points(attained, "attained", 3)
    xc = _points(commanded, "commanded", 2)
    n, k = x.shape[:2]
    if xc.shape[0] != k:
        raise ISO9283Error(
            f"commanded has {xc.shape[0]} poses but attained has {k} per cycle (shape {x.shape})"
        )
    if names is None:
        names = tuple(f"P{i + 1}" for i in range(k))
    if len(names) != k:
        raise ISO9283Error(f"names must give {k} pose names, got {len(names)}")
    ap = np.empty(k)
    ap_xyz = np.empty((k, 3))
    rp = np.empty(k)
    for i in range(k):
        ap[i], ap_xyz[i] = pose_accuracy(x[:, i], xc[i])
        rp[i] = pose_repeatability(x[:, i])
    warnings = ()
    if n != ISO_CYCLES:
        warnings = (f"{n} cycles evaluated; ISO 9283 prescribes {ISO_CYCLES}",)
    return PoseCharacteristics(
        names=tuple(names),
        ap_m=ap,
        ap_xyz_m=ap_xyz,
        rp_m=rp,
        barycentre_m=x.mean(axis=0),
        n_cycles=int(n),
        warnings=warnings,
    )
