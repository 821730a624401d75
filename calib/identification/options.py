"""The options of :func:`calib.identification.identify`, typed and checked once.

:class:`IdentifyOptions` is a frozen dataclass: every field has a type, a default and a check in
``__post_init__`` with a message that names the field. :func:`resolve_options` turns the old
keyword style (``identify(ds, model, robust="huber")``) into an :class:`IdentifyOptions`,
refusing an unknown keyword by name, and refuses options the chosen method would ignore
(``method="paper"`` with ``robust="huber"`` used to be silently a plain fit).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from calib.identification.errors import IdentificationError

__all__ = ["BASE_PIVOTS", "IdentifyOptions", "resolve_options"]

#: How :func:`~calib.identification.identify` expresses base-frame corrections
#: (``estimate_base=True``): ``"data_origin"``: ``base <- Exp(w, v) base``, a rotation about
#: the data frame's origin in its axes (a tracker two metres away couples every rotation with a
#: translation, and which base columns duplicate theta1 and d1 depends on the registration);
#: ``"robot_base"``: ``base <- base Exp(w, v)``, about the start model's base origin in its
#: axes, where ``base_rz`` and ``base_tz`` are exactly ``theta1`` and ``d1`` for any start.
BASE_PIVOTS: tuple[str, ...] = ("data_origin", "robot_base")

#: Options only the ``default`` identifier uses, and only the ``paper`` one.
_DEFAULT_ONLY = ("use_covariance", "robust", "huber_threshold", "ftol", "gtol", "base_pivot")
_PAPER_ONLY = ("weighted", "pinv_rcond")


def _positive(name: str, value: Any, kind: type = float) -> None:
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise IdentificationError(f"{name} must be a {kind.__name__}, got {value!r}")
    if kind is int and not float(value).is_integer():
        raise IdentificationError(f"{name} must be an integer, got {value!r}")
    if not (math.isfinite(float(value)) and value > 0):
        raise IdentificationError(f"{name} must be finite and > 0, got {value!r}")


@dataclass(frozen=True)
class IdentifyOptions:
    """Options of :func:`calib.identification.identify` (defaults are the recommended ones).

    Attributes:
        target_offset: initial flange point ``(3,)`` m, flange frame; ``None``: the dataset's.
        estimate_base: estimate the 6 base parameters too (``default`` only); ``None``: yes
            when the dataset's frame is not ``base``.
        use_covariance: GLS with the dataset's covariances (``default`` only).
        weighted: the ``paper`` method weighted by the covariances (``paper`` only; its
            method is ordinary least squares).
        robust: ``None`` or ``"huber"``: robust loss (``default`` only).
        huber_threshold: ``c`` on the whitened per-pose residual norm (``robust="huber"``);
            ``None``: ``sqrt(chi2_3.ppf(0.99)) = 3.37``.
        max_iter: iteration limit of either solver.
        ftol, gtol: Levenberg-Marquardt stopping rules (``default`` only).
        xtol: step stopping rule of either solver.
        rank_rtol: dependent-column tolerance of the QR pass.
        pinv_rcond: relative singular-value cut-off of the paper's pseudo-inverse (``paper``
            only); 1e-10 lets the weakly observable d2 - d3 direction take metre-sized steps
            once the data carry a registration error.
        enforce_limits: refuse joint angles outside ``model.joint_limits``.
        base_pivot: one of :data:`BASE_PIVOTS` (``default`` with ``estimate_base`` only);
            ``None`` (the default): ``"robot_base"``, whose conditioning does not depend on
            where the data frame is (:mod:`calib.identification`).
        allow_implausible: turn the errors for a physically impossible dataset or result
            (points a thousand times the robot's size, a D-H length changed by a quarter of the
            reach) into warnings; for a deliberate experiment only.
    """

    target_offset: tuple[float, float, float] | None = None
    estimate_base: bool | None = None
    use_covariance: bool = True
    weighted: bool = False
    robust: str | None = None
    huber_threshold: float | None = None
    max_iter: int = 100
    ftol: float = 1e-12
    xtol: float = 1e-12
    gtol: float = 1e-10
    rank_rtol: float = 1e-6
    pinv_rcond: float = 1e-6
    enforce_limits: bool = True
    base_pivot: str | None = None
    allow_implausible: bool = False

    def __post_init__(self) -> None:
        if self.target_offset is not None:
            off = np.asarray(self.target_offset, dtype=object)
            try:
                vals = np.asarray(off, dtype=np.float64)
            except (TypeError, ValueError) as exc:
                raise IdentificationError(
                    f"target_offset must be 3 finite numbers in m, got {self.target_offset!r}"
                ) from exc
            if vals.shape != (3,) or not np.all(np.isfinite(vals)):
                raise IdentificationError(
                    f"target_offset must be 3 finite numbers in m, got {self.target_offset!r}"
                )
            object.__setattr__(self, "target_offset", tuple(float(v) for v in vals))
        for name in ("use_covariance", "weighted", "enforce_limits", "allow_implausible"):
            if not isinstance(getattr(self, name), bool | np.bool_):
                raise IdentificationError(
                    f"{name} must be True or False, got {getattr(self, name)!r}"
                )
        if self.estimate_base is not None and not isinstance(self.estimate_base, bool | np.bool_):
            raise IdentificationError(
                f"estimate_base must be True, False or None, got {self.estimate_base!r}"
            )
        if self.robust not in (None, "huber"):
            raise IdentificationError(f"robust={self.robust!r} is unknown; use None or 'huber'")
        if self.huber_threshold is not None:
            _positive("huber_threshold", self.huber_threshold)
            if self.robust is None:
                raise IdentificationError(
                    "huber_threshold is given but robust is None: the threshold would be "
                    "ignored; add robust='huber'"
                )
        _positive("max_iter", self.max_iter, int)
        object.__setattr__(self, "max_iter", int(self.max_iter))
        for name in ("ftol", "xtol", "gtol", "rank_rtol", "pinv_rcond"):
            _positive(name, getattr(self, name))
        if self.base_pivot is not None and self.base_pivot not in BASE_PIVOTS:
            raise IdentificationError(
                f"base_pivot={self.base_pivot!r} is unknown; use one of {BASE_PIVOTS}"
            )

    def changed(self) -> tuple[str, ...]:
        """Names of the fields that differ from their defaults."""
        return tuple(
            f.name for f in dataclasses.fields(self) if not _same(getattr(self, f.name), f.default)
        )

    def check_method(self, method: str) -> None:
        """Refuse options that ``method`` would ignore, naming them.

        Raises:
            IdentificationError: e.g. ``robust`` or ``huber_threshold`` with ``"paper"``.
        """
        changed = self.changed()
        if method == "paper":
            if self.estimate_base:
                raise IdentificationError(
                    "estimate_base=True is not part of the paper's method (its base is the "
                    "registered one, held fixed); use method='default' to estimate the base"
                )
            ignored = [n for n in _DEFAULT_ONLY if n in changed]
            other = "default"
        else:
            ignored = [n for n in _PAPER_ONLY if n in changed]
            other = "paper"
        if ignored:
            raise IdentificationError(
                f"method={method!r} does not use {ignored} (options of method={other!r} "
                f"only); drop them or use method={other!r}"
            )


def _same(a: Any, b: Any) -> bool:
    return a is b or (type(a) is type(b) and a == b)


_FIELDS = tuple(f.name for f in dataclasses.fields(IdentifyOptions))


def resolve_options(
    options: IdentifyOptions | None, kwargs: Mapping[str, Any], method: str
) -> IdentifyOptions:
    """One :class:`IdentifyOptions` from an options object and/or old-style keywords.

    Keywords override the fields of ``options``; ``target_offset`` may be any array-like.

    Raises:
        IdentificationError: an unknown keyword (named, with the valid ones), a bad value, an
            option ``method`` ignores, or ``options`` not an :class:`IdentifyOptions`.
    """
    if options is not None and not isinstance(options, IdentifyOptions):
        raise IdentificationError(
            f"options must be a calib.identification.IdentifyOptions, got {type(options).__name__}"
        )
    unknown = sorted(set(kwargs) - set(_FIELDS))
    if unknown:
        raise IdentificationError(
            f"unknown options {unknown} for identify(); valid: {sorted(_FIELDS)}"
        )
    kw: dict[str, Any] = dict(kwargs)
    if kw.get("target_offset") is not None:
        kw["target_offset"] = _as_offset(kw["target_offset"])
    base = IdentifyOptions() if options is None else options
    opts = dataclasses.replace(base, **kw) if kw else base
    opts.check_method(method)
    return opts


def _as_offset(value: ArrayLike) -> tuple[float, ...] | Any:
    arr = np.asarray(value)
    if arr.dtype.kind in "iuf" and arr.shape == (3,):
        return tuple(float(v) for v in arr)
    return value
