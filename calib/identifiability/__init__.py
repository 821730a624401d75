"""Which kinematic parameters a pose set can identify, and which combine into one.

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
