"""Inverse kinematics on any :class:`calib.kinematics.KinematicModel`, batched over targets.

Problem. For target ``k`` find joint angles ``q`` inside the joint limits such that a point
``p_flange`` fixed in the flange frame lands on ``x_k`` (reference frame of the model, m) and,
optionally, the flange rotation equals ``R_k``. The residual is::

    e(q) = [ x_k - p(q) ;  log(R_k R(q)^T) ]          (m ; rad, rotation vector in the ref frame)

with the Jacobian ``J = [J_p ; J_w]``: ``J_p = model.joint_jacobian`` (columns
``z_{i-1} x (p - o_{i-1})``) and ``J_w`` the z axes of the D-H frames ``z_{i-1}`` (the angular
velocity of a revolute chain, e.g. Siciliano et al., *Robotics*, 2009, eq. 3.30). Near the solution
``log(R_k R^T) ~ J_w dq``, so both blocks are consistent first-order models.

Method. Levenberg-Marquardt (damped least squares, Wampler 1986; Nakamura and Hanafusa 1986)::

    dq = (J^T J + lambda I)^{-1} J^T e,     q <- P(q + dq)

``P`` projects onto the joint-limit box *inside* the iteration (projected LM); joints already on
a limit whose step points outwards are removed from the step (their Jacobian columns zeroed) and
the step recomputed, so the other joints keep making progress. ``lambda`` is adapted per target:
a step that lowers ``|e|^2`` is accepted and ``lambda`` divided by 10; otherwise it is rejected
and ``lambda`` multiplied by 10. Near the solution the step is Gauss-Newton and converges
quadratically, so 1e-9 m and 1e-9 rad are reached in a few iterations. All targets iterate
together as ``(N, 6, 6)`` batched solves.

Arm configuration. A 6R arm with a wrist reaches most poses in up to eight ways (shoulder
front/back, elbow up/down, wrist flip/no flip). :func:`arm_configuration` measures three signed
dimensionless indicators in [-1, 1] from the D-H frames (geometric, so they do not depend on
the D-H sign conventions of a particular arm); each vanishes at the matching singularity:

* shoulder: signed distance of the wrist centre (origin of D-H frame 4) from axis 1 along the
  x axis of frame 1 (the direction from axis 1 to axis 2), divided by the arm length
  ``|o_2 - o_1| + |o_w - o_2|``: in front (+) or behind (-); zero with the wrist centre on axis 1;
* elbow: ``z_1 . ((o_2 - o_1) x (o_w - o_2)) / (|o_2 - o_1| |o_w - o_2|)``, the sine of the bend
  at the elbow about axis 2;
* wrist: ``z_4 . (z_3 x z_5)``, the sine of the angle between axes 4 and 6 about axis 5 (``+-sin
  q_5`` for a spherical wrist).

An indicator with magnitude below ``config_threshold`` (default 1e-3) is at a singularity and not
judged. The reference configuration is the seed's; an indicator undetermined at the seed (the
KR 5 arc's home has ``q_5 = 0``) is fixed by the first solved target whose indicator is
determined. A solution whose signs differ from the reference is a *flip*.

Seeding. Every target starts from its seed (``seed`` ``(N, 6)``, or one seed for all), all
targets in one batch. Targets that do not converge or flip are then re-solved, batched: (1) from
the solution of the nearest solved target in the reference configuration (seed chaining, in
rounds, so newly solved targets seed their neighbours); (2) by continuation from the seed along
the straight line from the seed's pose to the target; (3) from the 12, then 48, nodes of a fixed
regular grid of joint angles in the reference configuration whose poses are nearest the target.
No randomness is involved: the same input gives the same output. With ``chain=True`` targets
are solved strictly one after the other, each seeded from the previous solution (slower; for
paths where joints 4 and 6 must stay continuous beyond +-180 deg).

Targets that the link lengths prove out of reach (:func:`outside_reach`: the wrist centre a
target fixes lies outside the shell links 2 to 4 can reach, for arms with a spherical wrist) get
the first attempt only: no retry could succeed, and on random targets the retries of hopeless ones
cost most of the time.

Unreachable targets. A target that no seed brings below the tolerance is reported by
:class:`UnreachableTargetError`: its index, position in mm and how far outside the reach it
lies, estimated by the converged residual (the distance from the target to the closest point the
arm reaches within its limits, a local minimum of ``|e|``), in mm (and deg for orientation).

The one public import path of the package's names; its parts: ``_solve.py`` (:func:`solve`,
:class:`IKResult`, the inputs' checks), ``_lm.py`` (the batched LM core), ``_configuration.py``
(shoulder, elbow and wrist signs), ``_reach.py`` (the proven reach bound), ``_retries.py`` (solved
neighbours, continuation, the start grid, strict chaining) and ``errors.py``.
"""

from calib.ik._configuration import CONFIGURATION_NAMES, arm_configuration
from calib.ik._reach import outside_reach
from calib.ik._solve import IKResult, solve
from calib.ik.errors import ConfigurationFlipError, UnreachableTargetError

__all__ = [
    "CONFIGURATION_NAMES",
    "ConfigurationFlipError",
    "IKResult",
    "UnreachableTargetError",
    "arm_configuration",
    "outside_reach",
    "solve",
]
