"""Calibration datasets: joint angles and measured target positions, with a CSV format.

CSV format (one calibration dataset, one row per pose)::

    # target_offset_mm: 60, 40, 100
    # frame: base
    # sensor: laser_tracker
    q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg,x_mm,y_mm,z_mm,cxx_mm2,cxy_mm2,cxz_mm2,cyy_mm2,cyz_mm2,czz_mm2,sensor
    10.0,-80.0,...

* Metadata: lines starting with ``#`` before the column header, ``# key: value``. Known keys:
  ``target_offset_mm`` or ``target_offset_m`` (three numbers, the nominal target point on the
  flange, flange frame), ``frame`` (the frame of the points: ``base`` or a sensor frame name).
  Any other key is kept verbatim in :attr:`Dataset.metadata`.
* Joint angles: ``q1_deg .. qn_deg`` or ``q1_rad .. qn_rad`` (D-H joint variables), all
  ``n`` present; each column states its own unit.
* Position: ``x_mm, y_mm, z_mm`` or ``x_m, y_m, z_m``.
* Optional covariance (all six or none): ``cxx, cxy, cxz, cyy, cyz, czz`` with suffix ``_mm2``
  or ``_m2``; the 3x3 matrix must be symmetric positive definite.
* Optional ``sensor`` column (text, no commas).

The reader is strict (:func:`load_csv`): the file is UTF-8 (a byte-order mark is accepted, a
Latin-1 file is refused with its line); every column name is one known quantity in one unit
and each quantity appears once (``q1_deg`` with ``q1_rad``, ``q0_deg``, ``q01_deg``, a repeated
or empty name, e.g. from a trailing comma, are refused); joints run ``q1 .. qn`` without gaps
(and ``n`` is the model's joint count when a model is given); every cell is a finite decimal
number (``1_0``, ``nan``, ``inf`` and non-ASCII digits are refused) of a plausible magnitude (a
position or target offset within 1 km, a joint angle within four turns, a covariance entry
within (1 km)^2: beyond is a corrupt cell or a unit slip); a header key appears once.
Any violation is a :class:`DatasetError` naming the file, the line and the column.

Writing goes to a temporary file in the same
directory, flushed and fsynced, then renamed over the target (``os.replace``), so a reader
never sees a half-written file.
"""

from __future__ import annotations

import csv
import io
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from calib.io._dataset_csv import (
    _ANG_SCALE,
    _COV_INDEX,
    _COV_KEYS,
    _LEN_SCALE,
    DatasetError,
    _read_fields,
)
from calib.io.files import atomic_write_text
from calib.units import MM2_PER_M2

__all__ = ["Dataset", "DatasetError", "load_csv"]

Array = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class Dataset:
    """One calibration dataset.

    Attributes:
        q: ``(N, n)`` joint angles, rad (D-H joint variables).
        points: ``(N, 3)`` measured target positions, m, in :attr:`frame`.
        cov: optional ``(N, 3, 3)`` measurement covariances, m^2 (symmetric positive definite).
        target_offset: optional ``(3,)`` nominal target point on the flange, flange frame, m.
        frame: the frame of ``points`` (``"base"`` or a sensor frame name).
        sensor: optional ``(N,)`` sensor name per row.
        metadata: other header items, verbatim.
    """

    q: Array
    points: Array
    cov: Array | None = None
    target_offset: Array | None = None
    frame: str = "base"
    sensor: tuple[str, ...] | None = None
    metadata: dict[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        q = np.array(self.q, dtype=np.float64)
        if q.ndim != 2 or q.shape[0] < 1 or q.shape[1] < 1:
            raise DatasetError(f"q must be (N, n) joint angles in rad, got shape {q.shape}")
        n_poses = q.shape[0]
        pts = np.array(self.points, dtype=np.float64)
        if pts.shape != (n_poses, 3):
            raise DatasetError(f"points must be ({n_poses}, 3) m to match q, got {pts.shape}")
        for name, arr in (("q", q), ("points", pts)):
            if not np.all(np.isfinite(arr)):
                row = int(np.flatnonzero(~np.all(np.isfinite(arr), axis=1))[0])
                raise DatasetError(
                    f"{name} has NaN or inf (pose {row}); drop missing measurements first"
                )
        cov = None
        if self.cov is not None:
            cov = np.array(self.cov, dtype=np.float64)
            if cov.shape != (n_poses, 3, 3):
                raise DatasetError(f"cov must be ({n_poses}, 3, 3) m^2, got {cov.shape}")
            if not np.all(np.isfinite(cov)):
                raise DatasetError("cov has NaN or inf; give finite covariances or none")
            asym = np.max(np.abs(cov - cov.transpose(0, 2, 1)))
            if asym > 1e-9 * max(float(np.max(np.abs(cov))), 1e-300):
                raise DatasetError(f"cov is not symmetric (max |C - C^T| = {asym:.3g} m^2)")
            eig = np.linalg.eigvalsh(cov)
            bad = np.flatnonzero(eig[:, 0] <= 0)
            if bad.size:
                raise DatasetError(
                    f"cov of pose {int(bad[0])} is not positive definite (eigenvalues "
                    f"{(eig[bad[0]] * MM2_PER_M2).tolist()} mm^2); {bad.size} such poses"
                )
            cov.setflags(write=False)
        off = None
        if self.target_offset is not None:
            off = np.array(self.target_offset, dtype=np.float64)
            if off.shape != (3,) or not np.all(np.isfinite(off)):
                raise DatasetError(f"target_offset must be 3 finite values in m, got {off}")
            off.setflags(write=False)
        sensor = None
        if self.sensor is not None:
            sensor = tuple(str(s) for s in self.sensor)
            if len(sensor) != n_poses:
                raise DatasetError(f"sensor must have {n_poses} entries, got {len(sensor)}")
            if any("," in s or "\n" in s for s in sensor):
                raise DatasetError("sensor names must not contain commas or newlines")
        if not isinstance(self.frame, str) or not self.frame or "\n" in self.frame:
            raise DatasetError(f"frame must be a non-empty one-line name, got {self.frame!r}")
        q.setflags(write=False)
        pts.setflags(write=False)
        object.__setattr__(self, "q", q)
        object.__setattr__(self, "points", pts)
        object.__setattr__(self, "cov", cov)
        object.__setattr__(self, "target_offset", off)
        object.__setattr__(self, "sensor", sensor)
        object.__setattr__(self, "metadata", dict(self.metadata))

    @property
    def n_poses(self) -> int:
        """Number of rows ``N``."""
        return self.q.shape[0]

    def subset(self, index: ArrayLike) -> Dataset:
        """The rows ``index`` (boolean mask or integer indices) as a new dataset."""
        idx = np.asarray(index)
        if idx.dtype == bool:
            if idx.shape != (self.n_poses,):
                raise DatasetError(f"mask must have {self.n_poses} entries, got {idx.shape}")
            idx = np.flatnonzero(idx)
        idx = idx.astype(np.intp)
        return Dataset(
            q=self.q[idx],
            points=self.points[idx],
            cov=None if self.cov is None else self.cov[idx],
            target_offset=self.target_offset,
            frame=self.frame,
            sensor=None if self.sensor is None else tuple(self.sensor[i] for i in idx),
            metadata=self.metadata,
        )

    def to_csv(
        self,
        path: str | os.PathLike[str],
        *,
        angle_unit: str = "deg",
        length_unit: str = "mm",
    ) -> Path:
        """Write the dataset in the documented CSV format, atomically (temp file + rename).

        Args:
            path: destination file.
            angle_unit: ``"deg"`` or ``"rad"`` for the joint columns.
            length_unit: ``"mm"`` or ``"m"`` for positions (covariance in its square).

        Returns:
            The written path.
        """
        if angle_unit not in _ANG_SCALE:
            raise DatasetError(f"angle_unit must be 'deg' or 'rad', got {angle_unit!r}")
        if length_unit not in _LEN_SCALE:
            raise DatasetError(f"length_unit must be 'mm' or 'm', got {length_unit!r}")
        lu, au = _LEN_SCALE[length_unit], _ANG_SCALE[angle_unit]
        area = f"{length_unit}2"
        buf = io.StringIO()
        if self.target_offset is not None:
            vals = ", ".join(repr(float(v / lu)) for v in self.target_offset)
            buf.write(f"# target_offset_{length_unit}: {vals}\n")
        buf.write(f"# frame: {self.frame}\n")
        for k, v in self.metadata.items():
            if k in ("frame",) or k.startswith("target_offset"):
                continue
            buf.write(f"# {k}: {v}\n".replace("\r", " "))
        cols = [f"q{i + 1}_{angle_unit}" for i in range(self.q.shape[1])]
        cols += [f"{c}_{length_unit}" for c in "xyz"]
        if self.cov is not None:
            cols += [f"{c}_{area}" for c in _COV_KEYS]
        if self.sensor is not None:
            cols.append("sensor")
        writer = csv.writer(buf, lineterminator="\n")
        writer.writerow(cols)
        for k in range(self.n_poses):
            row = [repr(float(v / au)) for v in self.q[k]]
            row += [repr(float(v / lu)) for v in self.points[k]]
            if self.cov is not None:
                row += [repr(float(self.cov[k][i, j] / lu**2)) for i, j in _COV_INDEX]
            if self.sensor is not None:
                row.append(self.sensor[k])
            writer.writerow(row)
        return atomic_write_text(path, buf.getvalue())


def load_csv(path: str | os.PathLike[str], *, model: Any | None = None) -> Dataset:
    """Load and validate a calibration dataset CSV (format in the module docstring).

    Strict: every column name is one known quantity in one unit, each quantity at most once;
    the file is UTF-8 (a byte-order mark is accepted); every cell is a finite decimal number
    (``1_0``, ``nan``, ``inf`` are refused). Errors name the file, the line and the column.

    Args:
        path: the CSV file.
        model: optional :class:`calib.kinematics.KinematicModel` (anything with ``n_joints``):
            the file must then have exactly its joints ``q1 .. qn``.

    Returns:
        A :class:`Dataset` in SI units (rad, m, m^2).

    Raises:
        DatasetError: not UTF-8, missing, duplicate, empty-named or unknown columns, a
            quantity in two units, joint numbers that do not fit, unknown units, non-numeric
            or non-finite cells, absurd magnitudes (module docstring), covariance not positive
            definite, bad header items.
    """
    n_joints = None if model is None else int(model.n_joints)
    return Dataset(**_read_fields(path, n_joints))
