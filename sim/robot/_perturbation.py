"""Geometric errors of the physical robot: link errors, joint zero offsets, fixture offset.

The true link transform of joint ``i`` is the nominal D-H transform at the offset joint angle
composed with a small rigid error on the right (issue 2, item 7)::

    A_i_true(q_i) = A_i_nominal(q_i + joint_offset_i) @ E_i,
    E_i = [Exp(w_i), t_i],   link_errors[i] = (w_i, t_i)   (rotation vector rad, translation m)

``E_i`` has all six degrees of freedom, so errors that a D-H row cannot express (axis 3
tilted towards the parallel axis 2, a shift of a frame along its own ``y`` axis) exist. With
``dh_expressible_only`` the errors are instead D-H row deltas ``dh_delta[i] = (dtheta, dd, da,
dalpha)`` added to the nominal row, ``E_i = I``, and the true robot is itself a
:class:`calib.kinematics.KinematicModel` (:meth:`Perturbation.true_dh_model`).

The fixture offset ``f`` shifts the whole measurement fixture in the flange frame: a target
nominally at ``p`` in the flange frame truly sits at ``p + f``.

Every component is drawn independently from a zero-mean normal distribution with the
configured standard deviation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

import numpy as np
from numpy.typing import ArrayLike, NDArray

from calib import transforms as tf
from calib.kinematics import KinematicModel
from calib.units import MM_PER_M, to_deg
from sim.errors import SimInputError

__all__ = ["Perturbation", "PerturbationConfig"]

Array = NDArray[np.float64]

N_JOINTS = 6


@dataclass(frozen=True)
class PerturbationConfig:
    """Standard deviations of the geometric errors (per component), SI units.

    Defaults follow issue 2: 0.2 mm and 0.02 deg per link, 0.02 deg joint offsets, 0.2 mm
    fixture offset.

    Attributes:
        link_translation_std_m: std of each translation component of ``E_i`` (or of ``d_i`` and
            ``a_i`` with ``dh_expressible_only``), metres.
        link_rotation_std_rad: std of each rotation-vector component of ``E_i`` (or of
            ``theta_i`` and ``alpha_i``), radians.
        joint_offset_std_rad: std of each joint zero offset, radians.
        fixture_std_m: std of each component of the fixture offset, metres.
        dh_expressible_only: draw D-H row deltas instead of full 6-DOF link errors.
    """

    link_translation_std_m: float = 0.2e-3
    link_rotation_std_rad: float = math.radians(0.02)
    joint_offset_std_rad: float = math.radians(0.02)
    fixture_std_m: float = 0.2e-3
    dh_expressible_only: bool = False

    def __post_init__(self) -> None:
        for f in fields(self):
            if f.name == "dh_expressible_only":
                if not isinstance(self.dh_expressible_only, bool | np.bool_):
                    raise SimInputError(
                        f"dh_expressible_only must be a bool, got {self.dh_expressible_only!r}"
                    )
                continue
            value = getattr(self, f.name)
            try:
                v = float(value)
            except (TypeError, ValueError) as exc:
                raise SimInputError(f"{f.name} must be a number, got {value!r}") from exc
            if not math.isfinite(v) or v < 0.0:
                raise SimInputError(
                    f"{f.name} must be a finite standard deviation >= 0, got {value!r}; "
                    "use 0 to switch this error off"
                )
            object.__setattr__(self, f.name, v)

    @classmethod
    def none(cls) -> PerturbationConfig:
        """A configuration that draws no error at all."""
        return cls(0.0, 0.0, 0.0, 0.0)


def _array(value: ArrayLike | None, shape: tuple[int, ...], name: str, unit: str) -> Array:
    a = np.zeros(shape) if value is None else np.array(value, dtype=np.float64)
    if a.shape != shape:
        raise SimInputError(f"{name} must have shape {shape} ({unit}), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise SimInputError(f"{name} contains NaN or inf")
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class Perturbation:
    """One drawn set of geometric errors (see module docstring).

    Attributes:
        link_errors: ``(6, 6)`` per link ``(w_x, w_y, w_z, t_x, t_y, t_z)``: rotation vector
            (rad) and translation (m) of the right-composed error ``E_i``.
        joint_offsets: ``(6,)`` joint zero offsets (rad): the true joint angle is the commanded
            (encoder) angle plus this.
        fixture_offset: ``(3,)`` shift of the fixture in the flange frame, metres.
        dh_delta: ``(6, 4)`` D-H row deltas ``(theta, d, a, alpha)`` (rad, m, m, rad).
        dh_expressible: True when the link errors are D-H row deltas (``link_errors`` zero).
    """

    link_errors: Array = field(default=None)  # type: ignore[assignment]
    joint_offsets: Array = field(default=None)  # type: ignore[assignment]
    fixture_offset: Array = field(default=None)  # type: ignore[assignment]
    dh_delta: Array = field(default=None)  # type: ignore[assignment]
    dh_expressible: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "link_errors", _array(self.link_errors, (N_JOINTS, 6), "link_errors", "rad, m")
        )
        object.__setattr__(
            self, "joint_offsets", _array(self.joint_offsets, (N_JOINTS,), "joint_offsets", "rad")
        )
        object.__setattr__(
            self, "fixture_offset", _array(self.fixture_offset, (3,), "fixture_offset", "m")
        )
        object.__setattr__(
            self, "dh_delta", _array(self.dh_delta, (N_JOINTS, 4), "dh_delta", "rad, m, m, rad")
        )
        object.__setattr__(self, "dh_expressible", bool(self.dh_expressible))
        if self.dh_expressible and np.any(self.link_errors != 0.0):
            raise SimInputError(
                "link_errors must be zero when dh_expressible is set: give the errors as dh_delta"
            )

    # ------------------------------------------------------------------ construction
    @classmethod
    def zero(cls) -> Perturbation:
        """No error at all: the physical robot equals the nominal one."""
        return cls()

    @classmethod
    def draw(cls, config: PerturbationConfig, rng: np.random.Generator) -> Perturbation:
        """Draw independent zero-mean normal errors with the configured std.

        The draw order is fixed (link errors or D-H deltas, then joint offsets, then the
        fixture), so the same generator state gives bit-identical perturbations.

        Args:
            config: the standard deviations.
            rng: the generator to draw from.

        Raises:
            ValueError: ``config`` or ``rng`` of the wrong type.
        """
        if not isinstance(config, PerturbationConfig):
            raise SimInputError(f"config must be a PerturbationConfig, got {type(config).__name__}")
        if not isinstance(rng, np.random.Generator):
            raise SimInputError(
                f"rng must be a numpy.random.Generator (np.random.default_rng(seed)), got "
                f"{type(rng).__name__}"
            )
        rot, trans = config.link_rotation_std_rad, config.link_translation_std_m
        if config.dh_expressible_only:
            scale = np.array([rot, trans, trans, rot])
            dh_delta = rng.standard_normal((N_JOINTS, 4)) * scale
            link_errors = np.zeros((N_JOINTS, 6))
        else:
            scale = np.array([rot, rot, rot, trans, trans, trans])
            link_errors = rng.standard_normal((N_JOINTS, 6)) * scale
            dh_delta = np.zeros((N_JOINTS, 4))
        joint_offsets = rng.standard_normal(N_JOINTS) * config.joint_offset_std_rad
        fixture = rng.standard_normal(3) * config.fixture_std_m
        return cls(
            link_errors=link_errors,
            joint_offsets=joint_offsets,
            fixture_offset=fixture,
            dh_delta=dh_delta,
            dh_expressible=config.dh_expressible_only,
        )

    # ------------------------------------------------------------------ views
    def error_transforms(self) -> Array:
        """``(6, 4, 4)`` the right-composed link errors ``E_i = [Exp(w_i), t_i]``."""
        return tf.homogeneous(tf.rotvec_to_matrix(self.link_errors[:, :3]), self.link_errors[:, 3:])

    def true_dh(self, nominal: KinematicModel) -> Array:
        """``(6, 4)`` D-H rows of the true robot before the link errors ``E_i``.

        ``theta_i`` carries the joint offset and, with D-H expressible errors, every column
        carries its row delta.
        """
        _check_model(nominal)
        dh = np.array(nominal.dh, dtype=np.float64) + self.dh_delta
        dh[:, 0] += self.joint_offsets
        return dh

    def link_fixed_transforms(self, nominal: KinematicModel) -> Array:
        """``(6, 4, 4)`` the joint-independent part of each true link transform.

        ``A_i_true(q_i) = Rz(q_i) @ L_i`` with
        ``L_i = Rz(theta_i + off_i) Tz(d_i) Tx(a_i) Rx(alpha_i) Ry(beta_i) E_i``.
        """
        dh = self.true_dh(nominal)
        true = nominal.with_(dh=dh)
        fixed = true.link_transforms(np.zeros((1, N_JOINTS)))[0]
        return fixed @ self.error_transforms()

    def true_dh_model(self, nominal: KinematicModel) -> KinematicModel:
        """The true robot as a kinematic model (only when the errors are D-H expressible).

        Its joint variables are the commanded (encoder) angles: the joint offsets are in
        ``theta``. The fixture offset is not part of the model: the true targets sit at
        ``offset + fixture_offset`` in its flange frame (:meth:`true_target_offset`).

        Raises:
            ValueError: the perturbation has full 6-DOF link errors, which a D-H table cannot
                express; draw with ``PerturbationConfig(dh_expressible_only=True)``.
        """
        if not self.dh_expressible and np.any(self.link_errors != 0.0):
            raise SimInputError(
                "this perturbation has full 6-DOF link errors that no D-H table expresses; "
                "draw it with PerturbationConfig(dh_expressible_only=True) to get a true D-H model"
            )
        return nominal.with_(dh=self.true_dh(nominal), name=f"{nominal.name} (true)")

    def true_target_offset(self, offset: ArrayLike) -> Array:
        """Where a fixture point nominally at ``offset`` (flange frame, m) truly is."""
        p = np.asarray(offset, dtype=np.float64)
        if p.shape[-1:] != (3,):
            raise SimInputError(f"offset must be (3,) or (N, 3) in metres, got {p.shape}")
        return p + self.fixture_offset

    def summary_mm_deg(self) -> str:
        """The perturbation as a text table: mm and degrees."""
        lines = []
        if self.dh_expressible:
            lines.append(
                f"{'link':>4} {'dtheta [deg]':>13} {'dd [mm]':>9} {'da [mm]':>9} "
                f"{'dalpha [deg]':>13}"
            )
            for i, (th, d, a, al) in enumerate(self.dh_delta):
                lines.append(
                    f"{i + 1:>4d} {to_deg(th):>13.5f} {d * MM_PER_M:>9.4f} {a * MM_PER_M:>9.4f} "
                    f"{to_deg(al):>13.5f}"
                )
        else:
            lines.append(
                f"{'link':>4} {'wx [deg]':>9} {'wy [deg]':>9} {'wz [deg]':>9} "
                f"{'tx [mm]':>9} {'ty [mm]':>9} {'tz [mm]':>9}"
            )
            for i, e in enumerate(self.link_errors):
                w, t = to_deg(e[:3]), e[3:] * MM_PER_M
                lines.append(
                    f"{i + 1:>4d} {w[0]:>9.5f} {w[1]:>9.5f} {w[2]:>9.5f} "
                    f"{t[0]:>9.4f} {t[1]:>9.4f} {t[2]:>9.4f}"
                )
        offs = " ".join(f"{v:+.5f}" for v in to_deg(self.joint_offsets))
        lines.append(f"joint offsets [deg]: {offs}")
        fix = " ".join(f"{v:+.4f}" for v in self.fixture_offset * MM_PER_M)
        lines.append(f"fixture offset [mm] (flange frame): {fix}")
        return "\n".join(lines)


def _check_model(nominal: KinematicModel) -> None:
    if not isinstance(nominal, KinematicModel):
        raise SimInputError(f"nominal must be a KinematicModel, got {type(nominal).__name__}")
    if nominal.n_joints != N_JOINTS:
        raise SimInputError(f"nominal must have {N_JOINTS} joints, got {nominal.n_joints}")
