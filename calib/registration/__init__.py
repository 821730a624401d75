"""Rigid registration of corresponding point sets: the paper's methods and a maximum-likelihood one.

``register(source, target, method)`` returns the transform ``T_target_source`` (``p_target = R
p_source + t``) with residuals and diagnostics. Methods (``METHODS``):

* ``"characteristic_line"``: Liu et al., Sensors 2016, section 3.1, eqs. (1)-(12).
* ``"three_point"``: the intermediate frame of three non-collinear points.
* ``"rodrigues"``: Cayley/Rodrigues parameterisation by linear least squares.
* ``"svd"``: Arun et al. 1987 / Kabsch with Umeyama's 1991 reflection guard.
* ``"quaternion"``: Horn 1987 closed form.
* ``"ml"``: maximum likelihood with anisotropic per-point covariances in both sets.

All methods centre the points first, work in float64 and judge degeneracy by relative thresholds,
so the answer does not depend on the length unit; coordinates so large or small that products of
them would overflow or underflow (beyond about 1e100 or 1e-100) are scaled internally by a power
of two. ``register_batch`` runs many trials at once (vectorised for ``svd``, ``quaternion`` and
``ml``).

Every registration is checked for a scale mismatch between the clouds and for residuals larger
than the noise and model error explain (:mod:`calib.registration._diagnostics` states the rules
and their thresholds); a failure adds a line to ``warnings`` and issues a
:class:`SuspiciousRegistrationWarning`, as does an ``ml`` run that did not converge.
"""

from calib.registration._checks import MirroredDataWarning
from calib.registration._diagnostics import SuspiciousRegistrationWarning
from calib.registration._inputs import METHODS
from calib.registration._register import register
from calib.registration.batch import register_batch
from calib.registration.characteristic_line import CoincidenceStep, coincidence_table
from calib.registration.errors import DegenerateGeometryError
from calib.registration.result import BatchRegistration, Registration

__all__ = [
    "METHODS",
    "BatchRegistration",
    "CoincidenceStep",
    "DegenerateGeometryError",
    "MirroredDataWarning",
    "Registration",
    "SuspiciousRegistrationWarning",
    "coincidence_table",
    "register",
    "register_batch",
]
