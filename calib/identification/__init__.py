"""Identification of a kinematic model's parameters from measured flange-point positions.

The one public import path of the package's names: :func:`identify` and the solve's statistics
(``_identify.py``), the options (``options.py``: :class:`IdentifyOptions`), the result
(``result.py``: :class:`Identification`, :class:`RemovedParameter`, :func:`parameter_values`) and
the errors (``errors.py``); private parts: ``_setup.py`` (checked data, Hayati rows, the estimated
parameter set), ``_solvers.py`` (Gauss-Newton with the pseudo-inverse, Levenberg-Marquardt) and
``_checks.py`` (the warnings).
"""

from calib.identification._identify import METHODS, identify
from calib.identification._setup import hayati_model
from calib.identification.errors import IdentificationError
from calib.identification.options import BASE_PIVOTS, IdentifyOptions
from calib.identification.result import Identification, RemovedParameter, parameter_values

__all__ = [
    "BASE_PIVOTS",
    "METHODS",
    "Identification",
    "IdentificationError",
    "IdentifyOptions",
    "RemovedParameter",
    "hayati_model",
    "identify",
    "parameter_values",
]
