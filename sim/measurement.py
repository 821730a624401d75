"""What a virtual sensor returns: points in its own frame, their covariance, and the misses.

A :class:`Measurement` is what a real instrument's software would export: the mean of the
repeated readings of each point in the instrument's frame, its covariance, and for every point
that could not be measured a reason (never a silent NaN). Rows of missing points hold NaN in
``points`` and ``cov`` *and* ``valid == False`` with a non-empty ``reasons`` entry, so code that
forgets to check ``valid`` fails loudly instead of using made-up numbers; use
:meth:`Measurement.valid_points` or :meth:`Measurement.require_all_valid`.

Units: metres (points), square metres (covariances).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from sim.errors import MissingMeasurementError, SimInputError

__all__ = ["Measurement"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Measurement:
    """Points measured by one sensor, in that sensor's frame.

    Attributes:
        points: ``(N, 3)`` mean of the repeats, m, in ``frame`` (NaN only where ``~valid``).
        cov: ``(N, 3, 3)`` covariance of ``points``, m^2 (NaN only where ``~valid``). For the
            camera rig, and for the tracker with its error model on, it includes the sensor's
            systematic part (``cov_random + cov_systematic``).
        valid: ``(N,)`` whether the point was measured.
        reasons: ``(N,)`` str, ``""`` when valid, otherwise why not (e.g.
            ``"beam blocked by link4"``, ``"smr faces away (52.1 deg > 30 deg)"``,
            ``"seen by 1 camera (needs 2)"``).
        frame: frame name of ``points`` (``"tracker"``, ``"camera_rig"``).
        sensor: sensor name.
        n_repeats: readings averaged per point.
        raw: ``(N, R, 3)`` the individual readings when requested, else ``None``.
        cov_random: ``(N, 3, 3)`` part of ``cov`` that averages out with repeats (already
            divided by ``n_repeats``), or ``None`` when equal to ``cov``.
        cov_systematic: ``(N, 3, 3)`` part that does not average out, or ``None``: the
            expected (common-mode) covariance of the sensor's systematic errors, which are the
            same at every repeat and correlated between the points of one station or rig.
        n_sources: ``(N,)`` cameras (or beams) that contributed, or ``None``.
        source_mask: ``(N, S)`` which of ``source_names`` contributed, or ``None``.
        source_names: names of the sources, e.g. ``("camera_0", ...)``.
        source_reasons: ``(N, S)`` str, why each source did not contribute (``""`` where it
            did), e.g. ``"outside image"``, ``"occluded by link4"``; or ``None``.
        target: name of the measured target (``"smr"``, ``"photo_0"``, ...).
    """

    points: Array
    cov: Array
    valid: NDArray[np.bool_]
    reasons: NDArray[np.str_]
    frame: str
    sensor: str
    n_repeats: int
    raw: Array | None = None
    cov_random: Array | None = None
    cov_systematic: Array | None = None
    n_sources: NDArray[np.int64] | None = None
    source_mask: NDArray[np.bool_] | None = None
    source_names: tuple[str, ...] = field(default_factory=tuple)
    target: str = ""
    source_reasons: NDArray[np.str_] | None = None

    def __post_init__(self) -> None:
        n = self.points.shape[0]
        if self.points.shape != (n, 3) or self.cov.shape != (n, 3, 3):
            raise SimInputError(
                f"Measurement: points (N, 3) and cov (N, 3, 3) expected, got "
                f"{self.points.shape} and {self.cov.shape}"
            )
        if self.valid.shape != (n,) or self.reasons.shape != (n,):
            raise SimInputError("Measurement: valid and reasons must have shape (N,)")
        ok = np.all(np.isfinite(self.points[self.valid])) and np.all(
            np.isfinite(self.cov[self.valid])
        )
        if not ok:
            raise SimInputError("Measurement: a valid point has a non-finite value or covariance")
        if np.any(self.valid & (self.reasons != "")) or np.any(~self.valid & (self.reasons == "")):
            raise SimInputError("Measurement: every missing point needs a reason, valid ones none")

    def __len__(self) -> int:
        return int(self.points.shape[0])

    @property
    def n_valid(self) -> int:
        """Number of measured points."""
        return int(np.count_nonzero(self.valid))

    def valid_points(self) -> tuple[Array, Array, NDArray[np.int64]]:
        """``(points, cov, index)`` of the measured points only, with their row indices."""
        idx = np.flatnonzero(self.valid)
        return self.points[idx], self.cov[idx], idx

    def missing(self) -> dict[int, str]:
        """``{row: reason}`` for every missing point."""
        return {int(i): str(self.reasons[i]) for i in np.flatnonzero(~self.valid)}

    def require_all_valid(self) -> None:
        """Raise :class:`MissingMeasurementError` listing the missing points and why."""
        miss = self.missing()
        if miss:
            shown = "; ".join(f"#{i}: {r}" for i, r in list(miss.items())[:8])
            more = f" (and {len(miss) - 8} more)" if len(miss) > 8 else ""
            raise MissingMeasurementError(
                f"{self.sensor}: {len(miss)} of {len(self)} points not measured: {shown}{more}; "
                "drop them with valid_points() or change the poses"
            )

    def summary(self) -> str:
        """One line: counts and the most common reasons for misses."""
        miss = self.missing()
        if not miss:
            return f"{self.sensor}: {len(self)}/{len(self)} points measured"
        kinds: dict[str, int] = {}
        for r in miss.values():
            key = r.split("(")[0].strip()
            kinds[key] = kinds.get(key, 0) + 1
        top = ", ".join(f"{k}: {v}" for k, v in sorted(kinds.items(), key=lambda kv: -kv[1]))
        return f"{self.sensor}: {self.n_valid}/{len(self)} points measured; missing: {top}"
