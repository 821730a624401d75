"""Identifiability of kinematic parameters from position measurements.

The linearised position-error model (Liu et al. 2016, eq. (20); Hollerbach, Khalil and Gautier,
*Springer Handbook of Robotics*, ch. "Model identification") stacks, for poses ``k = 1..N``,

    delta_p_k = J_k delta_x,        J = [J_1; ...; J_N]  (3N x p),

where ``delta_x`` holds the chosen parameters (D-H rows, optionally the base frame, and the
target offset on the flange ``tx, ty, tz``) and the columns of ``J_k`` come from
:meth:`calib.kinematics.KinematicModel.parameter_jacobian` and ``offset_jacobian``.

A parameter set is identifiable from a pose set when ``J`` has full column rank. Columns are
*scaled* to unit norm before any rank decision (``J_s = J D^-1``, ``D = diag(|J_:j|)``), so the
condition number does not depend on the choice of metres against radians. Dependent columns are
found by QR with column pivoting (Businger and Golub 1965; ``J_s P = Q R``): the first ``r``
pivots span the column space and each remaining column ``j`` is expressed as
``J_s[:, j] = J_s[:, kept] c_j`` with ``c_j = R11^-1 R12[:, j]``. That sparse relation is what
the report names in D-H terms ("only d2 + d3 is identifiable").

Observability indices (Sun and Hollerbach, ICRA 2008, review of Borm and Menq 1991, Driels and
Pathre 1990, Nahvi and Hollerbach 1996), on the non-zero singular values ``s_1 >= ... >= s_r``
of the *unnormalised* Jacobian with angles scaled by a characteristic length ``L``
(``J_L = J diag(L for angles, 1 for lengths)``), so that two pose sets are compared on the same
parameter scale:

* ``O1 = (s_1 s_2 ... s_r)^(1/r) / sqrt(N)``   (Borm and Menq: product of singular values)
* ``O2 = s_r / s_1``                            (inverse condition number, Driels and Pathre)
* ``O3 = s_r``                                  (minimum singular value, Nahvi and Hollerbach)
* ``O4 = s_r^2 / s_1``                          (noise amplification index)
* ``O5 = 1 / sum_i (1 / s_i)``                  (Sun and Hollerbach)

Units: lengths in metres, angles in radians; ``J`` is dimensionless (m/m) for lengths and m/rad
for angles (times ``L`` in metres when length-scaled).

The one public import path of the package's names: :func:`analyse`, :func:`compare_pose_sets`,
:func:`full_jacobian` (``_analyse.py``), the kept columns and the dependent groups in D-H terms
(``_groups.py``), the report types (``report.py``), the parameters' names (``parameter_names.py``)
and the errors (``errors.py``).
"""

from calib.identifiability._analyse import analyse, column_indices, compare_pose_sets, full_jacobian
from calib.identifiability.errors import IdentifiabilityError
from calib.identifiability.parameter_names import (
    OFFSET_PARAMETER_NAMES,
    candidate_parameters,
    full_parameter_names,
    is_angle,
    paper_parameters,
)
from calib.identifiability.report import DeficientGroup, IdentifiabilityReport, Observability

__all__ = [
    "OFFSET_PARAMETER_NAMES",
    "DeficientGroup",
    "IdentifiabilityError",
    "IdentifiabilityReport",
    "Observability",
    "analyse",
    "candidate_parameters",
    "column_indices",
    "compare_pose_sets",
    "full_jacobian",
    "full_parameter_names",
    "is_angle",
    "paper_parameters",
]
