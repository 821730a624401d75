"""Identify: the calibration measurements carried into the base frame, then identified.

Per way of finding the base frame (a cube registration, method [19], or none: the base estimated
with the kinematics), a sensor's measurements of the calibration poses (the laser tracker's
of the SMR by default, or the camera rig's of a photogrammetry target: pass that target's
``target_offset``, :data:`TARGET_OFFSETS`) become a
:class:`calib.dataset.Dataset`, and :func:`calib.identification.identify` fits the kinematic
model: the paper's 27-parameter identifier (Gauss-Newton with the pseudo-inverse, base held) and
the default one (Hayati row, minimal set, GLS Levenberg-Marquardt). Everything in SI units.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from calib import transforms as tf
from calib.identification import Identification, identify
from calib.io.dataset import Dataset
from calib.kinematics import KinematicModel
from calib.registration import SuspiciousRegistrationWarning, register
from calib.uncertainty import transform_covariance
from models.kr5_arc import FIXTURE_TARGETS, SMR_OFFSET

__all__ = [
    "IDENTIFIERS",
    "SIMULTANEOUS",
    "TARGET_OFFSETS",
    "Calibrated",
    "base_frame_dataset",
    "calibrate_registered",
    "calibrate_simultaneous",
    "regauge_base",
]

Array = NDArray[np.float64]

#: The identifiers of :func:`calib.identification.identify`, the paper's first.
IDENTIFIERS: tuple[str, ...] = ("paper", "default")
#: Base frame estimated together with the kinematics (no separate registration).
SIMULTANEOUS = "simultaneous"
#: Fixture target name -> its nominal offset on the flange, m (the SMR and the photo targets).
TARGET_OFFSETS: dict[str, Array] = {
    t.name: np.asarray(t.offset, dtype=np.float64) for t in FIXTURE_TARGETS
}


@dataclass
class Calibrated:
    """One way of getting the base frame followed by one identifier.

    Attributes:
        key: ``"<method>/<identifier>"``.
        method: registration method (a registration method, ``axis_rotation`` or
            ``simultaneous``).
        identifier: ``"paper"`` or ``"default"``.
        T_base_tracker: ``(4, 4)`` the estimate used to carry the sensor's points into the base
            frame (the tracker's; the camera rig's ``T_base_camera`` when the rig measured).
        model: the identified model in the (estimated) base frame.
        target_offset: ``(3,)`` identified target position on the flange (the reflector, or the
            camera target the rig measured), m.
        identification: the :class:`calib.identification.Identification`.
    """

    key: str
    method: str
    identifier: str
    T_base_tracker: Array
    model: KinematicModel
    target_offset: Array
    identification: Identification

    @property
    def T_base_sensor(self) -> Array:
        """``T_base_tracker`` under its sensor-neutral name (sensor frame -> base frame)."""
        return self.T_base_tracker


def base_frame_dataset(
    q: Array,
    points_tracker: Array,
    cov_tracker: Array,
    T_base_tracker: Array,
    *,
    target_offset: Array = SMR_OFFSET,
    **metadata: str,
) -> Dataset:
    """Sensor measurements ``(N, 3)`` (m, covariance m^2) carried into the base frame.

    ``target_offset`` is the measured target's nominal offset on the flange (m): the SMR for
    the tracker, the camera target for the rig.
    """
    return Dataset(
        q=q,
        points=tf.apply(T_base_tracker, points_tracker),
        cov=transform_covariance(cov_tracker, T_base_tracker),
        target_offset=np.asarray(target_offset, dtype=np.float64),
        frame="base",
        **({"metadata": dict(metadata)} if metadata else {}),
    )


def calibrate_registered(
    nominal: KinematicModel,
    q: Array,
    points_tracker: Array,
    cov_tracker: Array,
    T_base: Mapping[str, Array],
    *,
    identifiers: Sequence[str] = IDENTIFIERS,
    paper_pinv_rcond: float | None = None,
    target_offset: Array = SMR_OFFSET,
) -> dict[str, Calibrated]:
    """Identify the model once per registration (``T_base[method]``) and identifier.

    Args:
        nominal: the nominal model (the start of every identification).
        q: ``(N, 6)`` joint commands of the calibration poses, rad.
        points_tracker: ``(N, 3)`` measured target positions, sensor frame, m.
        cov_tracker: ``(N, 3, 3)`` their covariance, m^2.
        T_base: method -> its estimate of ``T_base_tracker`` (``T_base_sensor``).
        identifiers: which identifiers to run, per method.
        paper_pinv_rcond: the paper identifier's pseudo-inverse cut-off (``None``: its default).
        target_offset: the measured target's nominal offset on the flange, m (the SMR's).

    Returns:
        ``{"<method>/<identifier>": Calibrated}`` in method then identifier order.
    """
    out: dict[str, Calibrated] = {}
    for method, tb in T_base.items():
        ds = base_frame_dataset(q, points_tracker, cov_tracker, tb, target_offset=target_offset)
        for name in identifiers:
            opts = {"pinv_rcond": paper_pinv_rcond} if name == "paper" else {}
            ident = identify(ds, nominal, name, **opts)
            key = f"{method}/{name}"
            out[key] = Calibrated(
                key, method, name, tb, ident.model, np.asarray(ident.target_offset), ident
            )
    return out


def calibrate_simultaneous(
    nominal: KinematicModel,
    q: Array,
    points_tracker: Array,
    cov_tracker: Array,
    *,
    target_offset: Array = SMR_OFFSET,
    frame: str = "tracker",
) -> Calibrated:
    """The base frame estimated together with the kinematics, from the sensor's frame.

    Started from a rigid (svd) fit of the nominal predictions to the measurements; the part of
    the base that position data cannot fix is put in the manufacturer's gauge
    (:func:`regauge_base`). ``target_offset`` (m) and ``frame`` name the measured target and
    the sensor frame (the tracker's SMR by default; the camera rig's target and
    ``"camera_rig"`` for the rig).
    """
    offset = np.asarray(target_offset, dtype=np.float64)
    with warnings.catch_warnings():
        # The start is only the identification's first guess: its residual holds the robot's
        # whole uncalibrated error (and, with the camera rig, millimetres of the rig's
        # systematic error), which the identification then fits and its own checks judge.
        warnings.simplefilter("ignore", SuspiciousRegistrationWarning)
        start = register(nominal.point(q, offset), points_tracker, "svd")  # T_sensor_base
    ds = Dataset(q=q, points=points_tracker, cov=cov_tracker, target_offset=offset, frame=frame)
    ident = identify(ds, nominal.with_(base=start.transform), "default", estimate_base=True)
    T_tb, model_b = regauge_base(ident.model, nominal)
    key = f"{SIMULTANEOUS}/default"
    return Calibrated(
        key,
        SIMULTANEOUS,
        "default",
        tf.inverse(T_tb),
        model_b,
        np.asarray(ident.target_offset),
        ident,
    )


def regauge_base(model: KinematicModel, nominal: KinematicModel) -> tuple[Array, KinematicModel]:
    """Split a model identified in a sensor frame into ``T_sensor_base`` and a base-frame model.

    Position data fix the base frame only up to a rotation about and a shift along axis 1,
    which trade exactly with ``theta1`` and ``d1`` (``Rz`` and ``Tz`` commute, so
    ``B Rz(q1 + theta1) Tz(d1) = [B Rz(dtheta) Tz(dd)] Rz(q1 + theta1_nom) Tz(d1_nom)`` with
    ``dtheta = theta1 - theta1_nom``, ``dd = d1 - d1_nom``). The gauge chosen here is the
    manufacturer's: ``theta1`` and ``d1`` at their nominal values, the difference moved into
    the base, ``T_sensor_base = B Rz(dtheta) Tz(dd)``. The chain is unchanged.

    Returns:
        ``(T_sensor_base (4, 4), model with identity base in the base frame)``.
    """
    dh = np.array(model.dh)
    dtheta = dh[0, 0] - nominal.dh[0, 0]
    dd = dh[0, 1] - nominal.dh[0, 1]
    T_sb = model.base @ tf.homogeneous(tf.rot_z(dtheta), [0.0, 0.0, dd])
    dh[0, 0] = nominal.dh[0, 0]
    dh[0, 1] = nominal.dh[0, 1]
    return T_sb, model.with_(dh=dh, base=np.eye(4))
