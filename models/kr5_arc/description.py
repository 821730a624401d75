"""Nominal data of the KUKA KR 5 arc: D-H table, joint limits, masses, measurement fixture.

Units: metres, radians, kilograms. D-H convention: standard (distal), link ``i`` is
``Rz(q_i + theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)`` (see :mod:`calib.kinematics`).

The D-H joint variables ``q`` relate to KUKA's controller axes ``A1..A6`` (degrees) by
``q = (-A1, A2, A3 - 90 deg, A4, A5, A6)``: KUKA's A1 turns the other way round the vertical
axis, and the elbow's D-H zero (forearm perpendicular to the upper arm) is A3 = +90 deg.
The joint limits below are KUKA's axis ranges carried through that map, the A3 range included
(a table elsewhere applies A3's range without the 90 degree shift; that is wrong).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from calib.kinematics import KinematicModel
from calib.units import to_deg, to_rad

__all__ = [
    "AXIS_RANGES_DEG",
    "DH_A",
    "DH_ALPHA",
    "DH_D",
    "DH_THETA_OFFSET",
    "FIXTURE_TARGETS",
    "HOME_Q",
    "JOINT_LIMITS",
    "LINK_MASSES",
    "SMR_OFFSET",
    "FixtureTarget",
    "axes_to_q",
    "dh_table",
    "nominal_model",
    "q_to_axes",
]

Array = NDArray[np.float64]

#: Standard D-H parameters of the KR 5 arc (KUKA data sheet dimensions), m and rad.
DH_D: Array = np.array([0.400, 0.0, 0.0, -0.620, 0.0, -0.115])
DH_A: Array = np.array([0.180, 0.600, 0.120, 0.0, 0.0, 0.0])
DH_ALPHA: Array = np.array([-np.pi / 2, 0.0, np.pi / 2, -np.pi / 2, np.pi / 2, np.pi])
DH_THETA_OFFSET: Array = np.zeros(6)

#: KUKA axis ranges A1..A6 in degrees (KR 5 arc specification).
AXIS_RANGES_DEG: Array = np.array(
    [
        [-155.0, 155.0],
        [-180.0, 65.0],
        [-15.0, 158.0],
        [-350.0, 350.0],
        [-130.0, 130.0],
        [-350.0, 350.0],
    ]
)

_SIGN = np.array([-1.0, 1.0, 1.0, 1.0, 1.0, 1.0])
_SHIFT_DEG = np.array([0.0, 0.0, -90.0, 0.0, 0.0, 0.0])


def axes_to_q(axes_deg: ArrayLike) -> Array:
    """KUKA axis angles A1..A6 (deg) to D-H joint variables q (rad): ``(-A1, A2, A3-90, ...)``."""
    a = np.asarray(axes_deg, dtype=np.float64)
    return to_rad(a * _SIGN + _SHIFT_DEG)


def q_to_axes(q: ArrayLike) -> Array:
    """D-H joint variables q (rad) to KUKA axis angles A1..A6 (deg); inverse of axes_to_q."""
    return (to_deg(np.asarray(q, dtype=np.float64)) - _SHIFT_DEG) * _SIGN


def _limits_from_axes(ranges_deg: Array) -> Array:
    ends = np.stack([axes_to_q(ranges_deg[:, 0]), axes_to_q(ranges_deg[:, 1])], axis=1)
    return np.sort(ends, axis=1)


#: ``(6, 2)`` joint limits in the D-H joint variables, radians.
JOINT_LIMITS: Array = _limits_from_axes(AXIS_RANGES_DEG)

#: The ``home`` keyframe: KUKA's A = (0, -90, 90, 0, 0, 0) deg, upper arm up, forearm forward.
HOME_Q: Array = axes_to_q([0.0, -90.0, 90.0, 0.0, 0.0, 0.0])

#: Link masses (kg): base, links 1..6. The arm weighs 127 kg (KUKA data sheet); the split
#: between links is an estimate from the casting volumes, heavy at the column and upper arm.
LINK_MASSES: Array = np.array([32.0, 35.0, 25.0, 20.0, 10.0, 4.0, 1.0])


@dataclass(frozen=True)
class FixtureTarget:
    """One target on the multi-faced measurement fixture mounted on the flange.

    Attributes:
        name: entity name (``smr`` for the tracker reflector, ``photo_k`` for camera targets).
        kind: ``"smr"`` (spherically mounted retroreflector) or ``"photogrammetry"``.
        offset: ``(3,)`` centre in the flange frame, metres.
        normal: ``(3,)`` unit direction the target faces, in the flange frame.
    """

    name: str
    kind: str
    offset: Array
    normal: Array


#: The tracker reflector's centre on the fixture, flange frame (m). Off the axis of joint 6:
#: a target on that axis hides joint 6's zero offset from any position measurement.
SMR_OFFSET: Array = np.array([0.060, 0.040, 0.100])


def _unit(v: list[float]) -> Array:
    a = np.asarray(v, dtype=np.float64)
    return a / np.linalg.norm(a)


#: The fixture: the SMR on its front face (facing along the flange z axis, the tool direction),
#: and four retro-reflective photogrammetry targets on the four side faces (+x, +y, -x, -y) of
#: a 40 mm block behind it, so that some face is in view of each camera and none shades the SMR.
FIXTURE_TARGETS: tuple[FixtureTarget, ...] = (
    FixtureTarget("smr", "smr", SMR_OFFSET, _unit([0.0, 0.0, 1.0])),
    FixtureTarget(
        "photo_0", "photogrammetry", SMR_OFFSET + [0.020, 0.0, -0.020], _unit([1.0, 0.0, 0.0])
    ),
    FixtureTarget(
        "photo_1", "photogrammetry", SMR_OFFSET + [0.0, 0.020, -0.020], _unit([0.0, 1.0, 0.0])
    ),
    FixtureTarget(
        "photo_2", "photogrammetry", SMR_OFFSET + [-0.020, 0.0, -0.020], _unit([-1.0, 0.0, 0.0])
    ),
    FixtureTarget(
        "photo_3", "photogrammetry", SMR_OFFSET + [0.0, -0.020, -0.020], _unit([0.0, -1.0, 0.0])
    ),
)


def dh_table() -> Array:
    """``(6, 4)`` nominal rows ``(theta_offset, d, a, alpha)``, m and rad."""
    return np.stack([DH_THETA_OFFSET, DH_D, DH_A, DH_ALPHA], axis=1)


def nominal_model(*, hayati: bool = False) -> KinematicModel:
    """The controller's nominal kinematic model of the KR 5 arc.

    Args:
        hayati: make row 2 a Hayati row (``beta2`` instead of ``d2``): axes 2 and 3 are
            parallel, where standard D-H is discontinuous.

    Returns:
        A :class:`calib.kinematics.KinematicModel` with base and tool at identity: the
        reference frame is the robot base frame and the flange frame is D-H frame 6.
    """
    flags = (False, True, False, False, False, False) if hayati else ()
    return KinematicModel(
        dh=dh_table(), hayati=flags, joint_limits=JOINT_LIMITS, name="KUKA KR 5 arc (nominal)"
    )
