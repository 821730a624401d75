"""Non-geometric errors of the physical robot: repeatability, lost motion, transmission, heat.

The geometric errors (``_perturbation.py``) and gravity sag (:mod:`sim.robot`) repeat
perfectly. A real arm also has (issue 13), each switched on separately in
:class:`RobotErrorConfig` (all off by default):

1. **Repeatability** (per visit). Each visit of a pose adds independent zero-mean normal jitter
   of std ``sigma_q`` to every joint angle. Sizing (ISO 9283 RP of the KR 5 arc data sheet,
   +-0.04 mm). With ``dq ~ N(0, sigma_q^2 I)`` the position error of the measured point is
   ``e = J dq ~ N(0, sigma_q^2 J J^T)``, ``J`` its ``(3, 6)`` joint Jacobian. ISO 9283 takes
   distances ``l = |x_j - x_bar|`` to the barycentre of ``n`` cycles, so
   ``x_j - x_bar ~ N(0, (n-1)/n sigma_q^2 J J^T)`` and the expected
   ``RP = l_bar + 3 S_l`` is, to first order in the estimators,

       RP = sigma_q sqrt((n-1)/n) (m(J) + 3 c4(n) s(J)),
       m(J) = E|z|, s(J)^2 = tr(J J^T) - m(J)^2,  z ~ N(0, J J^T),

   with ``c4(n)`` the bias of the sample standard deviation. ``m(J)`` is a 3-D Gauss-Hermite
   quadrature over the eigenvalues of ``J J^T`` (:func:`sim.iso9283.rp_per_joint_sigma`). At
   the five ISO cube points of :mod:`sim.iso9283` (SMR target, flange pointing down) the factor
   ``RP / sigma_q`` is 2.90, 2.63, 3.35, 3.37, 2.57 m/rad for ``P1 .. P5``; the data sheet value
   holds for the whole workspace, so the worst point (P4) sets, to first order,
   ``sigma_q = 0.04 mm / 3.367 m/rad = 1.188e-5 rad = 2.45 arcsec`` (same for all joints).
   The test itself reports the worst of the five points' 30-cycle estimates, with every other
   source on, which comes out 8.5 % above that (median over 40 seeds); the default is scaled
   down by that much, to 2.26 arcsec, so that the virtual arm's median RP is the data sheet's
   (:data:`ISO_TEST_CORRECTION`).
2. **Lost motion** (backlash and hysteresis, per visit). The attained angle of joint ``j``
   sits ``b_j / 2`` off the command on the side the gear is loaded against:
   ``dq_j = -s_j b_j / 2``. A joint whose gravity torque ``g_j`` (:meth:`sim.robot.SimRobot.
   gravity_torque`, the torque the servo must supply) is at least ``tau_j`` (the preload
   threshold) is held by gravity against one flank whichever way it came in, so
   ``s_j = sign(g_j)`` (gravity pulls towards ``-g_j``, the output lags that way, as after a
   move in ``+g_j``). Below the threshold the gear floats inside its hysteresis band and the
   last move decides: ``s_j = sign(q_cmd_j - q_prev_cmd_j)`` (kept from the previous move
   when the joint did not move; ``+1`` at the start of a session).
3. **Transmission error** (function of the angle, on whether a session is declared or not):
   ``dq_j = sum_k A_k sin(n_k q_cmd_j + phi_jk)``, phases ``phi_jk`` uniform in
   ``[0, 2 pi)`` drawn once per robot (:meth:`RobotErrorModel.draw`).
4. **Thermal growth** (per visit, from the visit's session time ``t``). Link ``i``'s
   translation (its D-H ``a_i``, ``d_i`` and link error translation) grows by
   ``alpha_i dT(t)``, ``dT(t) = dT_inf (1 - exp(-t / tau))`` (first-order warm-up from the
   start of the session, the arm cold at ``t = 0``). Gravity sag is solved on this warm
   geometry (``_sag.py``): longer links put the masses further out and the sag grows
   by about the same relative 1e-4.

Joint errors 1-3 are link-side angle errors: the servo holds ``q_cmd + dq`` and gravity sags
the arm from there (:meth:`sim.robot.SimRobot.deflected`). Units SI; arc-seconds and mm only in
the texts of :func:`error_budget_entries`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

import numpy as np
from numpy.typing import NDArray

from calib.units import ARCSEC, to_ppm
from sim.errors import SimInputError

__all__ = [
    "DEFAULT_JOINT_JITTER_STD_RAD",
    "DEFAULT_LOST_MOTION_RAD",
    "DEFAULT_PRELOAD_TORQUE_NM",
    "DEFAULT_THERMAL_EXPANSION_PER_K",
    "DEFAULT_THERMAL_RISE_K",
    "DEFAULT_THERMAL_TIME_CONSTANT_S",
    "DEFAULT_TRANSMISSION_AMPLITUDES_RAD",
    "DEFAULT_TRANSMISSION_ORDERS",
    "FIRST_ORDER_JITTER_STD_RAD",
    "ISO_TEST_CORRECTION",
    "RobotErrorConfig",
    "RobotErrorModel",
    "error_budget_entries",
]

Array = NDArray[np.float64]

N_JOINTS = 6

#: The first-order sizing of item 1: the jitter whose expected RP at the ISO cube's worst
#: point (P4) is the data sheet's 0.04 mm, rad (2.45 arcsec; tests/sim/test_robot_errors.py).
FIRST_ORDER_JITTER_STD_RAD = 1.188e-5
#: What the ISO 9283 test reports is more than that first-order figure: the worst of five
#: points, each RP estimated from 30 cycles (the maximum of noisy estimates is biased up;
#: P3's factor is within 0.5 % of P4's), with every other source on. At the first-order
#: jitter ``python -m scenarios.iso9283`` gave a median RP of 0.0434 mm over seeds 0-39
#: (5-95 %: 0.040 to 0.052 mm): 8.5 % high. The default is scaled by 0.04 / 0.0434.
ISO_TEST_CORRECTION = 0.04 / 0.0434
#: Per-visit joint jitter, rad (2.26 arcsec). Basis: KUKA KR 5 arc data sheet, pose
#: repeatability (ISO 9283) +-0.04 mm: the median RP of the virtual arm's ISO test (module
#: docstring, item 1, and the two figures above).
DEFAULT_JOINT_JITTER_STD_RAD = FIRST_ORDER_JITTER_STD_RAD * ISO_TEST_CORRECTION

#: Lost motion per joint, rad (6 arcsec = 0.1 arcmin). Basis: precision reducers of the
#: KR 5 class (cycloidal RV, harmonic drive) are catalogued with lost motion around 1 arcmin,
#: measured at +-3 % of rated torque; on a servoed arm held against gravity only the hysteresis
#: inside that band shows, and 0.1 arcmin puts the offset between opposite approach directions
#: (``J b``, about 1.5 m/rad x b at the ISO cube) near 0.04 mm, the same size as the data
#: sheet's unidirectional repeatability, which it must not dominate. An assumed fraction,
#: not a KR 5 arc measurement.
DEFAULT_LOST_MOTION_RAD = 6.0 * ARCSEC

#: Gravity torque per joint above which the gear is preloaded against one flank, N m (item 2):
#: 3 % of the reducer's rated output torque. Basis: reducer catalogues (Nabtesco RV, Harmonic
#: Drive) define lost motion as the hysteresis width measured at +-3 % of rated torque, i.e.
#: beyond that load the backlash is closed on the loaded side. Rated torques assumed for a
#: 5 kg / 1.4 m arm (not KR 5 arc figures): RV-class reducers on axes 1-3 (400, 400, 200 N m),
#: harmonic-drive class on the wrist (30, 30, 15 N m). With them joints 2 and 3 are always
#: preloaded (gravity torques 10-360 N m), joint 1 never on a level base, the wrist at some
#: poses.
DEFAULT_PRELOAD_TORQUE_NM: tuple[float, ...] = (12.0, 12.0, 6.0, 0.9, 0.9, 0.45)

#: Harmonic orders ``n_k`` of the transmission error in the joint angle.
DEFAULT_TRANSMISSION_ORDERS: tuple[int, ...] = (1, 2, 3)
#: Their amplitudes, rad (3, 2, 1 arcsec). Basis: reducer catalogues give angular
#: transmission errors below about 1 arcmin peak to peak (RV and harmonic drive classes), most
#: of it at tooth and input-shaft frequencies; the low orders of the output angle (bearing
#: run-out, eccentricity) are a few arc-seconds. Assumed split, not a KR 5 arc measurement.
DEFAULT_TRANSMISSION_AMPLITUDES_RAD: tuple[float, ...] = (3.0 * ARCSEC, 2.0 * ARCSEC, ARCSEC)

#: Linear expansion coefficient per link, 1/K. Basis: links 1-4 (column, arm, link arm) cast
#: aluminium alloy, 23e-6 /K; wrist links 5-6 steel, 11.5e-6 /K (handbook values; the material
#: split is an assumption for the KR 5 arc).
DEFAULT_THERMAL_EXPANSION_PER_K: tuple[float, ...] = (23e-6, 23e-6, 23e-6, 23e-6, 11.5e-6, 11.5e-6)
#: Steady temperature rise of the link structure after warm-up, K. Basis: warm-up studies of
#: small six-axis arms (e.g. Vocetka et al., Appl. Sci. 11 (2021) 10813, ABB IRB 1200) report
#: structure temperatures rising by a few kelvin over hours of running, with drift of the
#: order of 0.1 mm; 5 K is an assumed value of that order.
DEFAULT_THERMAL_RISE_K = 5.0
#: Time constant of the first-order warm-up, s (1 h). Basis: the same studies see the drift
#: settle after 2-4 h of running (about 3 tau); an assumed value of that order.
DEFAULT_THERMAL_TIME_CONSTANT_S = 3600.0


def _per_joint(value: object, name: str) -> tuple[float, ...]:
    a = np.broadcast_to(np.asarray(value, dtype=np.float64), (N_JOINTS,))
    if not np.all(np.isfinite(a)) or np.any(a < 0):
        raise SimInputError(f"{name} must be 1 or 6 finite values >= 0, got {value!r}")
    return tuple(float(v) for v in a)


@dataclass(frozen=True)
class RobotErrorConfig:
    """Which non-geometric errors the physical robot has, and their sizes (module docstring).

    Every switch is off by default; the sizes default to the values with their basis at the
    module's constants, so ``RobotErrorConfig(repeatability=True)`` is the data-sheet arm's
    repeatability.

    Attributes:
        repeatability: per-visit joint jitter on.
        joint_jitter_std_rad: its std per joint, rad (1 or 6 values).
        lost_motion: direction-dependent lost motion on.
        lost_motion_rad: lost motion ``b_j`` per joint, rad (1 or 6 values).
        preload_torque_nm: gravity torque ``tau_j`` above which lost motion follows gravity
            instead of the approach direction, N m (1 or 6 values; ``inf``: never).
        transmission: cyclic transmission error on.
        transmission_orders: harmonic orders in the joint angle.
        transmission_amplitudes_rad: one amplitude per order, rad.
        thermal: thermal growth of the links on.
        thermal_expansion_per_k: ``alpha_i`` per link, 1/K (1 or 6 values).
        thermal_rise_k: steady temperature rise ``dT_inf``, K.
        thermal_time_constant_s: warm-up time constant ``tau``, s.
    """

    repeatability: bool = False
    joint_jitter_std_rad: tuple[float, ...] | float = DEFAULT_JOINT_JITTER_STD_RAD
    lost_motion: bool = False
    lost_motion_rad: tuple[float, ...] | float = DEFAULT_LOST_MOTION_RAD
    preload_torque_nm: tuple[float, ...] | float = DEFAULT_PRELOAD_TORQUE_NM
    transmission: bool = False
    transmission_orders: tuple[int, ...] = DEFAULT_TRANSMISSION_ORDERS
    transmission_amplitudes_rad: tuple[float, ...] = DEFAULT_TRANSMISSION_AMPLITUDES_RAD
    thermal: bool = False
    thermal_expansion_per_k: tuple[float, ...] | float = DEFAULT_THERMAL_EXPANSION_PER_K
    thermal_rise_k: float = DEFAULT_THERMAL_RISE_K
    thermal_time_constant_s: float = DEFAULT_THERMAL_TIME_CONSTANT_S

    def __post_init__(self) -> None:
        for f in fields(self):
            if isinstance(f.default, bool) and not isinstance(getattr(self, f.name), bool):
                raise SimInputError(
                    f"{f.name} must be True or False, got {getattr(self, f.name)!r}"
                )
        for name in ("joint_jitter_std_rad", "lost_motion_rad", "thermal_expansion_per_k"):
            object.__setattr__(self, name, _per_joint(getattr(self, name), name))
        tau = np.broadcast_to(np.asarray(self.preload_torque_nm, dtype=np.float64), (N_JOINTS,))
        if np.any(np.isnan(tau)) or np.any(tau < 0):
            raise SimInputError(
                f"preload_torque_nm must be 1 or 6 values >= 0 in N m (inf: never preloaded), "
                f"got {self.preload_torque_nm!r}"
            )
        object.__setattr__(self, "preload_torque_nm", tuple(float(v) for v in tau))
        orders = tuple(int(n) for n in self.transmission_orders)
        amps = tuple(float(a) for a in self.transmission_amplitudes_rad)
        if any(n < 1 for n in orders) or len(amps) != len(orders):
            raise SimInputError(
                "transmission_orders must be integers >= 1 with one amplitude (rad) each, got "
                f"{self.transmission_orders!r} and {self.transmission_amplitudes_rad!r}"
            )
        if not all(math.isfinite(a) and a >= 0 for a in amps):
            raise SimInputError(f"transmission_amplitudes_rad must be >= 0 rad, got {amps!r}")
        object.__setattr__(self, "transmission_orders", orders)
        object.__setattr__(self, "transmission_amplitudes_rad", amps)
        if not (math.isfinite(self.thermal_rise_k) and self.thermal_rise_k >= 0):
            raise SimInputError(f"thermal_rise_k must be >= 0 K, got {self.thermal_rise_k!r}")
        if not (math.isfinite(self.thermal_time_constant_s) and self.thermal_time_constant_s > 0):
            raise SimInputError(
                f"thermal_time_constant_s must be > 0 s, got {self.thermal_time_constant_s!r}"
            )

    @classmethod
    def all_on(cls) -> RobotErrorConfig:
        """Every source on at its default size."""
        return cls(repeatability=True, lost_motion=True, transmission=True, thermal=True)

    @property
    def any_on(self) -> bool:
        """Whether any source is switched on."""
        return self.repeatability or self.lost_motion or self.transmission or self.thermal


@dataclass(frozen=True, eq=False)
class RobotErrorModel:
    """The non-geometric errors of one physical robot: the config and its per-robot draws.

    Attributes:
        config: the switches and sizes.
        transmission_phases: ``(6, K)`` phases ``phi_jk`` of the transmission harmonics, rad.
    """

    config: RobotErrorConfig = field(default_factory=RobotErrorConfig)
    transmission_phases: Array = field(default=None)  # type: ignore[assignment]

    def __post_init__(self) -> None:
        if not isinstance(self.config, RobotErrorConfig):
            raise SimInputError(
                f"config must be a RobotErrorConfig, got {type(self.config).__name__}"
            )
        k = len(self.config.transmission_orders)
        ph = self.transmission_phases
        ph = np.zeros((N_JOINTS, k)) if ph is None else np.array(ph, dtype=np.float64)
        if ph.shape != (N_JOINTS, k) or not np.all(np.isfinite(ph)):
            raise SimInputError(f"transmission_phases must be finite, shape {(N_JOINTS, k)} (rad)")
        ph.setflags(write=False)
        object.__setattr__(self, "transmission_phases", ph)

    @classmethod
    def none(cls) -> RobotErrorModel:
        """No non-geometric error (today's robot)."""
        return cls()

    @classmethod
    def draw(cls, config: RobotErrorConfig, rng: np.random.Generator) -> RobotErrorModel:
        """Draw the per-robot part (transmission phases, uniform in ``[0, 2 pi)``).

        Always draws the phases, whether the transmission error is on or not, so switching a
        source does not shift the random stream of the others.
        """
        if not isinstance(rng, np.random.Generator):
            raise SimInputError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
        phases = rng.uniform(0.0, 2.0 * np.pi, (N_JOINTS, len(config.transmission_orders)))
        return cls(config=config, transmission_phases=phases)

    # ------------------------------------------------------------------ models
    def transmission_error(self, q_cmd: Array) -> Array:
        """``(N, 6)`` transmission error ``dq`` (rad) at commanded angles ``(N, 6)``."""
        c = self.config
        out = np.zeros_like(q_cmd)
        for k, (order, amp) in enumerate(
            zip(c.transmission_orders, c.transmission_amplitudes_rad, strict=True)
        ):
            out += amp * np.sin(order * q_cmd + self.transmission_phases[:, k])
        return out

    def temperature_rise_k(self, t_s: Array | float) -> Array:
        """``dT(t) = dT_inf (1 - exp(-t / tau))``, K, at session times ``t_s`` (s, >= 0)."""
        c = self.config
        t = np.asarray(t_s, dtype=np.float64)
        return c.thermal_rise_k * -np.expm1(-t / c.thermal_time_constant_s)

    def link_scale(self, t_s: float) -> Array:
        """``(6,)`` factor ``1 + alpha_i dT(t)`` on each link's translation (ones when off)."""
        if not self.config.thermal:
            return np.ones(N_JOINTS)
        return 1.0 + np.asarray(self.config.thermal_expansion_per_k) * self.temperature_rise_k(t_s)

    def lost_motion_sign(
        self, direction: NDArray[np.int8], gravity_torque: Array | None = None
    ) -> NDArray[np.int8]:
        """``(6,)`` flank each joint rests on, ``s_j`` of item 2 (module docstring).

        Args:
            direction: ``(6,)`` approach direction of the move into the pose, +-1.
            gravity_torque: ``(6,)`` gravity torque the servo holds there, N m; ``None``
                (gravity off or unknown): the approach direction decides everywhere.
        """
        s = np.asarray(direction, dtype=np.int8)
        if gravity_torque is None:
            return s.copy()
        g = np.asarray(gravity_torque, dtype=np.float64)
        loaded = np.abs(g) >= np.asarray(self.config.preload_torque_nm)
        return np.where(loaded & (g != 0), np.sign(g), s).astype(np.int8)

    def visit_offset(
        self,
        direction: NDArray[np.int8],
        rng: np.random.Generator | None,
        gravity_torque: Array | None = None,
    ) -> tuple[Array, Array]:
        """``(jitter, lost_motion)`` joint offsets (6,) of one visit, rad.

        ``rng`` is drawn from (six standard normals) only when repeatability is on;
        ``gravity_torque`` (``(6,)``, N m) preloads the lost motion (:meth:`lost_motion_sign`).
        """
        c = self.config
        jitter = np.zeros(N_JOINTS)
        if c.repeatability:
            if rng is None:
                raise SimInputError("repeatability is on: move_through needs an rng")
            jitter = rng.standard_normal(N_JOINTS) * np.asarray(c.joint_jitter_std_rad)
        lost = np.zeros(N_JOINTS)
        if c.lost_motion:
            sign = self.lost_motion_sign(direction, gravity_torque)
            lost = -0.5 * sign * np.asarray(c.lost_motion_rad)
        return jitter, lost


def error_budget_entries(config: RobotErrorConfig) -> list[dict[str, object]]:
    """The robot's non-geometric error sources as rows of an error-budget table.

    Args:
        config: the switches and sizes.

    Returns:
        One dict per source, ``{"source", "size", "unit", "basis", "enabled"}``, sizes in the
        units users read (arc-seconds, N m, K); the preload threshold only with lost motion on.
    """
    if not isinstance(config, RobotErrorConfig):
        raise SimInputError(f"config must be a RobotErrorConfig, got {type(config).__name__}")
    amps = ", ".join(
        f"{a / ARCSEC:g} arcsec x{n}"
        for n, a in zip(config.transmission_orders, config.transmission_amplitudes_rad, strict=True)
    )
    alphas = "/".join(f"{to_ppm(a):g}" for a in config.thermal_expansion_per_k)
    rows = [
        {
            "source": "joint jitter per visit (repeatability)",
            "size": max(config.joint_jitter_std_rad) / ARCSEC,
            "unit": "arcsec (1 sigma, each joint)",
            "basis": "KR 5 arc data sheet: ISO 9283 RP +-0.04 mm, through the joint Jacobian at "
            "the ISO cube's worst point (2.45 arcsec), scaled by 0.922 so that the median RP of "
            "the virtual arm's ISO test (worst of five points, 30 cycles) is 0.04 mm",
            "enabled": config.repeatability,
        },
        {
            "source": "lost motion (backlash, hysteresis) by approach direction",
            "size": max(config.lost_motion_rad) / ARCSEC,
            "unit": "arcsec (full band b, each joint)",
            "basis": "RV / harmonic reducers ~1 arcmin lost motion at +-3 % rated torque; 0.1 "
            "arcmin shows on a gravity-loaded servoed arm (assumed; J b ~ 0.04 mm)",
            "enabled": config.lost_motion,
        },
        {
            "source": "cyclic joint transmission error",
            "size": sum(config.transmission_amplitudes_rad) / ARCSEC,
            "unit": "arcsec (sum of amplitudes, each joint)",
            "basis": f"harmonics {amps} of the joint angle; reducer catalogues <~1 arcmin p-p, "
            "low orders a few arcsec (assumed split)",
            "enabled": config.transmission,
        },
        {
            "source": "thermal growth of the links (warm-up)",
            "size": config.thermal_rise_k,
            "unit": "K (steady rise)",
            "basis": f"alpha {alphas} ppm/K (Al links 1-4, steel wrist), first-order warm-up, "
            f"tau {config.thermal_time_constant_s / 60:g} min; warm-up studies of small arms "
            "(Vocetka et al. 2021)",
            "enabled": config.thermal,
        },
    ]
    if config.lost_motion:
        # Listed only when on: the cell before the error floor had no such row.
        finite = [v for v in config.preload_torque_nm if math.isfinite(v)]
        rows.insert(
            2,
            {
                "source": "lost motion: gravity preload threshold (largest joint); above it "
                "the loaded flank, not the approach direction, sets the sign",
                "size": max(finite) if finite else 0.0,
                "unit": "N m (3 % of the rated torque)",
                "basis": "reducer catalogues measure lost motion at +-3 % of rated torque; "
                "rated torques assumed 400/400/200/30/30/15 N m (RV class axes 1-3, harmonic "
                "wrist), not KR 5 arc figures",
                "enabled": True,
            },
        )
    return rows
