"""Homogeneous transforms and rotation conversions, vectorised over a leading axis.

Conventions (see ARCHITECTURE.md):
    * A transform is named for where it takes points: ``T_a_b`` maps a point given in frame
      ``b`` into frame ``a``: ``p_a = T_a_b @ p_b``.
    * Rotations are active and right-handed; angles in radians, lengths in metres.
    * Quaternions are scalar-first, ``(w, x, y, z)``, unit norm, ``w >= 0`` on output.
    * Every function accepts a single object or a stack along the leading axis
      (``(3,)`` or ``(N, 3)``, ``(3, 3)`` or ``(N, 3, 3)``, ``(4, 4)`` or ``(N, 4, 4)``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from calib.errors import InvalidInputError

__all__ = [
    "apply",
    "axis_angle_matrix",
    "cross",
    "cross_terms",
    "homogeneous",
    "inverse",
    "matrix_to_quaternion",
    "matrix_to_rotvec",
    "matrix_to_rpy",
    "quaternion_to_matrix",
    "rot_x",
    "rot_y",
    "rot_z",
    "rotation_angle",
    "rotvec_to_matrix",
    "rpy_to_matrix",
    "skew",
    "translation",
]

Array = NDArray[np.float64]


def _angles(angle: ArrayLike) -> tuple[Array, Array]:
    a = np.asarray(angle, dtype=np.float64)
    return np.cos(a), np.sin(a)


def _stack_rotation(rows: list[list[Array]]) -> Array:
    """Stack a 3x3 nested list of arrays of one shape into ``(..., 3, 3)``."""
    return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)


def rot_x(angle: ArrayLike) -> Array:
    """Rotation by ``angle`` (rad) about the x axis: ``(3, 3)`` or ``(N, 3, 3)``."""
    c, s = _angles(angle)
    o, z = np.ones_like(c), np.zeros_like(c)
    return _stack_rotation([[o, z, z], [z, c, -s], [z, s, c]])


def rot_y(angle: ArrayLike) -> Array:
    """Rotation by ``angle`` (rad) about the y axis: ``(3, 3)`` or ``(N, 3, 3)``."""
    c, s = _angles(angle)
    o, z = np.ones_like(c), np.zeros_like(c)
    return _stack_rotation([[c, z, s], [z, o, z], [-s, z, c]])


def rot_z(angle: ArrayLike) -> Array:
    """Rotation by ``angle`` (rad) about the z axis: ``(3, 3)`` or ``(N, 3, 3)``."""
    c, s = _angles(angle)
    o, z = np.ones_like(c), np.zeros_like(c)
    return _stack_rotation([[c, -s, z], [s, c, z], [z, z, o]])


def cross_terms(a: Sequence[Any], b: Sequence[Any]) -> tuple[Any, Any, Any]:
    """The components of ``a x b`` from the three components of ``a`` and of ``b``.

    ``(a1 b2 - a2 b1, a2 b0 - a0 b2, a0 b1 - a1 b0)``: the project's one cross-product formula.
    The components may be Python floats (a 3-vector as a tuple: a few hundred nanoseconds, where
    numpy's per-call cost on a single 3-vector is a microsecond or more) or arrays of one
    broadcastable shape (:func:`cross` passes the last-axis slices).
    """
    a0, a1, a2 = a
    b0, b1, b2 = b
    return (a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0)


def cross(a: ArrayLike, b: ArrayLike) -> Array:
    """``a x b`` over the last axis (length 3), broadcast like :func:`numpy.cross`.

    :func:`cross_terms` of the last-axis components: the same products and differences as
    :func:`numpy.cross` (bit-identical results) without its axis bookkeeping, which dominates
    for small batches (the IK and Jacobian loops).
    """
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    parts = cross_terms((a[..., 0], a[..., 1], a[..., 2]), (b[..., 0], b[..., 1], b[..., 2]))
    return np.stack(parts, axis=-1)


def skew(v: ArrayLike) -> Array:
    """Cross-product matrix ``[v]x`` with ``[v]x @ w == cross(v, w)``."""
    v = np.asarray(v, dtype=np.float64)
    z = np.zeros_like(v[..., 0])
    x, y, w = v[..., 0], v[..., 1], v[..., 2]
    return _stack_rotation([[z, -w, y], [w, z, -x], [-y, x, z]])


def axis_angle_matrix(axis: ArrayLike, angle: ArrayLike) -> Array:
    """Rotation by ``angle`` (rad) about a unit-normalised ``axis`` (Rodrigues' formula).

    ``R = I + sin(t) K + (1 - cos(t)) K^2`` with ``K = [u]x`` and ``u = axis / |axis|``.

    Raises:
        ValueError: if an axis has zero length.
    """
    axis = np.asarray(axis, dtype=np.float64)
    norm = np.linalg.norm(axis, axis=-1, keepdims=True)
    if np.any(norm == 0.0):
        raise InvalidInputError(
            "axis_angle_matrix: axis has zero length; give a non-zero direction"
        )
    k = skew(axis / norm)
    c, s = _angles(angle)
    c = c[..., None, None]
    s = s[..., None, None]
    return np.eye(3) + s * k + (1.0 - c) * (k @ k)


def rotvec_to_matrix(rotvec: ArrayLike) -> Array:
    """Rotation matrix of a rotation vector (axis times angle, rad); exact near zero."""
    r = np.asarray(rotvec, dtype=np.float64)
    theta = np.linalg.norm(r, axis=-1)[..., None, None]
    k = skew(r)
    small = theta < 1e-8
    safe = np.where(small, 1.0, theta)
    a = np.where(small, 1.0 - theta**2 / 6.0, np.sin(safe) / safe)
    b = np.where(small, 0.5 - theta**2 / 24.0, (1.0 - np.cos(safe)) / safe**2)
    return np.eye(3) + a * k + b * (k @ k)


def matrix_to_quaternion(rotation: ArrayLike) -> Array:
    """Unit quaternion ``(w, x, y, z)``, ``w >= 0``, of a rotation matrix (Shepperd's method)."""
    r = np.asarray(rotation, dtype=np.float64)
    flat = r.reshape(-1, 3, 3)
    out = np.empty((flat.shape[0], 4))
    tr = np.trace(flat, axis1=1, axis2=2)
    diag = np.stack([tr, flat[:, 0, 0], flat[:, 1, 1], flat[:, 2, 2]], axis=1)
    choice = np.argmax(diag, axis=1)
    for i, (m, k) in enumerate(zip(flat, choice, strict=True)):
        if k == 0:
            s = 2.0 * np.sqrt(1.0 + tr[i])
            q = [
                0.25 * s,
                (m[2, 1] - m[1, 2]) / s,
                (m[0, 2] - m[2, 0]) / s,
                (m[1, 0] - m[0, 1]) / s,
            ]
        elif k == 1:
            s = 2.0 * np.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
            q = [
                (m[2, 1] - m[1, 2]) / s,
                0.25 * s,
                (m[0, 1] + m[1, 0]) / s,
                (m[0, 2] + m[2, 0]) / s,
            ]
        elif k == 2:
            s = 2.0 * np.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
            q = [
                (m[0, 2] - m[2, 0]) / s,
                (m[0, 1] + m[1, 0]) / s,
                0.25 * s,
                (m[1, 2] + m[2, 1]) / s,
            ]
        else:
            s = 2.0 * np.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
            q = [
                (m[1, 0] - m[0, 1]) / s,
                (m[0, 2] + m[2, 0]) / s,
                (m[1, 2] + m[2, 1]) / s,
                0.25 * s,
            ]
        out[i] = q
    out /= np.linalg.norm(out, axis=1, keepdims=True)
    out[out[:, 0] < 0] *= -1.0
    return out.reshape(r.shape[:-2] + (4,))


def quaternion_to_matrix(quaternion: ArrayLike) -> Array:
    """Rotation matrix of a quaternion ``(w, x, y, z)`` (normalised first).

    Raises:
        ValueError: if a quaternion has zero norm.
    """
    q = np.asarray(quaternion, dtype=np.float64)
    n = np.linalg.norm(q, axis=-1, keepdims=True)
    if np.any(n == 0.0):
        raise InvalidInputError("quaternion_to_matrix: quaternion has zero norm")
    w, x, y, z = np.moveaxis(q / n, -1, 0)
    return _stack_rotation(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def matrix_to_rotvec(rotation: ArrayLike) -> Array:
    """Rotation vector (axis times angle in [0, pi], rad) of rotation matrices: the SO(3) log.

    ``sin(t) u = vee((R - R^T) / 2)``, ``cos(t) = (tr R - 1) / 2``, ``t = atan2(|.|, cos)``,
    accurate near 0; near pi (``sin t`` below 1e-3 with ``cos t < 0``) the axis comes from the
    symmetric part, ``(R + R^T) / 2 - cos(t) I = (1 - cos t) u u^T``, its sign from the
    antisymmetric part. The axis from ``v / sin t`` has a round-off error of about
    ``eps / sin t``, so the switch at 1e-3 bounds the error by about 1e-13 rad everywhere.

    Args:
        rotation: ``(3, 3)`` or ``(..., 3, 3)`` rotation matrices.

    Returns:
        ``(3,)`` or ``(..., 3)`` rotation vectors, rad.
    """
    rot = np.asarray(rotation, dtype=np.float64)
    r = rot.reshape(-1, 3, 3)
    v = 0.5 * np.stack(
        [r[:, 2, 1] - r[:, 1, 2], r[:, 0, 2] - r[:, 2, 0], r[:, 1, 0] - r[:, 0, 1]], axis=1
    )
    s = np.linalg.norm(v, axis=1)
    c = 0.5 * (np.trace(r, axis1=1, axis2=2) - 1.0)
    t = np.arctan2(s, c)
    out = np.empty_like(v)
    regular = (s > 1e-3) | (c > 0)
    small = s < 1e-300
    scale = np.where(small, 1.0, t / np.where(small, 1.0, s))
    out[regular] = v[regular] * scale[regular, None]
    if np.any(~regular):
        idx = np.flatnonzero(~regular)
        ri = r[idx]
        sym = 0.5 * (ri + np.swapaxes(ri, 1, 2)) - c[idx, None, None] * np.eye(3)
        diag = np.diagonal(sym, axis1=1, axis2=2)
        j = np.argmax(diag, axis=1)
        col = sym[np.arange(idx.size), :, j]
        u = col / np.linalg.norm(col, axis=1, keepdims=True)
        sign = np.where(np.einsum("ni,ni->n", u, v[idx]) < 0, -1.0, 1.0)
        out[idx] = u * (sign * t[idx])[:, None]
    return out.reshape(rot.shape[:-2] + (3,))


def rpy_to_matrix(rpy: ArrayLike) -> Array:
    """Rotation of URDF roll-pitch-yaw angles (rad): ``Rz(yaw) Ry(pitch) Rx(roll)``.

    Args:
        rpy: ``(3,)`` or ``(N, 3)`` ``(roll, pitch, yaw)``, rad (fixed axes x, y, z).
    """
    a = np.asarray(rpy, dtype=np.float64)
    return rot_z(a[..., 2]) @ rot_y(a[..., 1]) @ rot_x(a[..., 0])


def matrix_to_rpy(rotation: ArrayLike) -> Array:
    """URDF roll-pitch-yaw ``(roll, pitch, yaw)`` (rad) of rotation matrices.

    Pitch is in [-pi/2, pi/2]; at pitch = +-pi/2 (gimbal lock, ``cos(pitch)`` below 1e-12) the
    whole rotation about the vertical goes into roll and yaw is 0.

    Args:
        rotation: ``(3, 3)`` or ``(..., 3, 3)`` rotation matrices.

    Returns:
        ``(3,)`` or ``(..., 3)`` angles, rad; ``rpy_to_matrix`` inverts it.
    """
    r = np.asarray(rotation, dtype=np.float64)
    cp = np.hypot(r[..., 0, 0], r[..., 1, 0])
    pitch = np.arctan2(-r[..., 2, 0], cp)
    lock = cp < 1e-12
    roll = np.where(
        lock, np.arctan2(-r[..., 1, 2], r[..., 1, 1]), np.arctan2(r[..., 2, 1], r[..., 2, 2])
    )
    yaw = np.where(lock, 0.0, np.arctan2(r[..., 1, 0], r[..., 0, 0]))
    return np.stack([roll, pitch, yaw], axis=-1)


def rotation_angle(rotation: ArrayLike) -> Array:
    """Angle (rad, in [0, pi]) of a rotation matrix, accurate for small and large angles."""
    return np.linalg.norm(matrix_to_rotvec(rotation), axis=-1)


def homogeneous(rotation: ArrayLike | None = None, translation_: ArrayLike | None = None) -> Array:
    """Assemble ``(4, 4)`` (or ``(N, 4, 4)``) transforms from rotations and translations."""
    r = np.eye(3) if rotation is None else np.asarray(rotation, dtype=np.float64)
    t = np.zeros(3) if translation_ is None else np.asarray(translation_, dtype=np.float64)
    lead = np.broadcast_shapes(r.shape[:-2], t.shape[:-1])
    out = np.zeros(lead + (4, 4))
    out[..., :3, :3] = r
    out[..., :3, 3] = t
    out[..., 3, 3] = 1.0
    return out


def translation(t: ArrayLike) -> Array:
    """Pure translation transform by ``t`` (metres)."""
    return homogeneous(None, t)


def inverse(transform: ArrayLike) -> Array:
    """Inverse of rigid transforms, ``[R^T, -R^T t]``, without a general matrix inverse."""
    t = np.asarray(transform, dtype=np.float64)
    rt = np.swapaxes(t[..., :3, :3], -1, -2)
    return homogeneous(rt, -np.einsum("...ij,...j->...i", rt, t[..., :3, 3]))


def apply(transform: ArrayLike, points: ArrayLike) -> Array:
    """Apply rigid transforms to points: ``R p + t``.

    Args:
        transform: ``(4, 4)``, applied to every point, or ``(N, 4, 4)``, one per point.
        points: ``(3,)`` or ``(N, 3)`` points in the transform's source frame.

    Returns:
        The points in the transform's destination frame, shaped like ``points``.
    """
    t = np.asarray(transform, dtype=np.float64)
    p = np.asarray(points, dtype=np.float64)
    if t.ndim == 2:
        return p @ t[:3, :3].T + t[:3, 3]
    return np.einsum("nij,nj->ni", t[:, :3, :3], p) + t[:, :3, 3]
