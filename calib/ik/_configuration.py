"""The arm configuration of a 6R arm: shoulder, elbow and wrist indicators and their signs.

The indicators are defined in :mod:`calib.ik` ("Arm configuration"): three signed,
dimensionless numbers in [-1, 1] measured from the D-H frames, each vanishing at its
singularity. The helpers here compare a solution's signs with the reference (the seed's) and
keep to it.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from calib import transforms as tf
from calib.errors import InvalidInputError
from calib.kinematics import KinematicModel

__all__ = ["CONFIGURATION_NAMES", "arm_configuration"]

Array = NDArray[np.float64]


#: Names of the three indicators of :func:`arm_configuration`, in column order.
CONFIGURATION_NAMES: tuple[str, str, str] = ("shoulder", "elbow", "wrist")


def arm_configuration(model: KinematicModel, q: ArrayLike) -> Array:
    """Signed shoulder, elbow and wrist indicators (module docstring) of joint angles.

    Args:
        model: a 6-joint model.
        q: ``(N, 6)`` or ``(6,)`` joint angles, rad.

    Returns:
        ``(N, 3)`` (or ``(3,)``) indicators in [-1, 1]: shoulder, elbow, wrist.

    Raises:
        ValueError: the model does not have 6 joints, or ``q`` is malformed.
    """
    if model.n_joints != 6:
        raise InvalidInputError(
            f"model: arm_configuration needs a 6-joint arm, got {model.n_joints} joints"
        )
    qq, single = model.check_q(q)
    out = _indicators(model.frames(qq))
    return out[0] if single else out


def _indicators(frames: Array) -> Array:
    o = frames[..., :3, 3]
    z = frames[..., :3, 2]
    o0, o1, o2, ow = o[:, 0], o[:, 1], o[:, 2], o[:, 4]
    z0 = z[:, 0]
    v = ow - o0
    v_perp = v - np.einsum("ni,ni->n", v, z0)[:, None] * z0
    x1 = frames[:, 1, :3, 0]
    x1_perp = x1 - np.einsum("ni,ni->n", x1, z0)[:, None] * z0
    upper, fore = o2 - o1, ow - o2
    n_up, n_fore = np.linalg.norm(upper, axis=1), np.linalg.norm(fore, axis=1)
    # Signed distance of the wrist centre from axis 1 along x1, per metre of arm length: it
    # vanishes at the shoulder singularity (wrist centre on axis 1).
    den = np.linalg.norm(x1_perp, axis=1) * (n_up + n_fore)
    shoulder = np.einsum("ni,ni->n", v_perp, x1_perp) / np.where(den > 0, den, 1.0)
    den = n_up * n_fore
    elbow = np.einsum("ni,ni->n", z[:, 1], tf.cross(upper, fore)) / np.where(den > 0, den, 1.0)
    wrist = np.einsum("ni,ni->n", z[:, 4], tf.cross(z[:, 3], z[:, 5]))
    return np.stack([shoulder, elbow, wrist], axis=1)


def _signs(ind: Array, threshold: float) -> NDArray[np.int64]:
    return np.where(np.abs(ind) < threshold, 0, np.sign(ind)).astype(np.int64)


def _raw_configuration(model: KinematicModel, q: Array) -> NDArray[np.int64]:
    """Raw signs of the indicators at ``q`` (``(N, 3)``; all zero unless a 6-joint arm)."""
    if model.n_joints != 6:
        return np.zeros((q.shape[0], 3), dtype=np.int64)
    return np.sign(_indicators(model.frames(q))).astype(np.int64)


def _fill_reference(ref: Array, cfg: Array, conv: Array) -> Array:
    """Indicators undetermined at the seed take the sign of the first solved target."""
    ref = ref.copy()
    for i in range(3):
        if ref[i] == 0:
            det = np.flatnonzero(conv & (cfg[:, i] != 0))
            if det.size:
                ref[i] = cfg[det[0], i]
    return ref


def _config_ok(cfg: Array, ref: Array) -> NDArray[np.bool_]:
    return ~np.any((ref != 0) & (cfg == -ref), axis=1)
