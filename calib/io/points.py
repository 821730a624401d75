"""Point files for registration: a point a line in mm, optional covariance and name, read strictly.

CSV format (one point per line, the same physical points in the same order in a source and a
target file)::

    # frame: tracker
    name,x_mm,y_mm,z_mm,cxx_mm2,cxy_mm2,cxz_mm2,cyy_mm2,cyz_mm2,czz_mm2
    P1,1834.2107,211.0032,-95.8101,1e-4,0,0,1e-4,0,1e-4
    ...

* Header items: lines starting with ``#`` before the column header, ``# key: value``; kept
  verbatim in :attr:`PointSet.metadata` (``frame`` is the usual one).
* Position: ``x_mm, y_mm, z_mm``, all three.
* Optional covariance, all six or none: ``cxx_mm2, cxy_mm2, cxz_mm2, cyy_mm2, cyz_mm2,
  czz_mm2``; each 3x3 matrix must be symmetric positive definite.
* Optional ``name`` column (text without commas); names must be unique within a file.

Columns may come in any order. Any other column, a duplicate or missing column, a line with the
wrong number of cells, a cell that is not a finite number or is beyond a plausible magnitude (a
coordinate beyond 1 km, a covariance entry beyond (1 km)^2: :func:`calib.io.cells.check_magnitude`)
or a covariance that is not positive definite is a :class:`PointsFileError` naming the file,
the line and the column. Lines that are
empty are skipped. Inside, points are metres and covariances square metres.
"""

from __future__ import annotations

import csv
import io
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from calib.io.cells import check_magnitude, decimal_number, header_items
from calib.io.errors import PointsFileError
from calib.io.files import atomic_write_text
from calib.units import MM, MM2, MM2_PER_M2, to_mm

__all__ = ["COLUMNS", "COV_COLUMNS", "PointSet", "PointsFileError", "load_points", "save_points"]

Array = NDArray[np.float64]

#: The position columns, mm.
COLUMNS: tuple[str, ...] = ("x_mm", "y_mm", "z_mm")
#: The optional covariance columns, mm^2, in the order of the upper triangle.
COV_COLUMNS: tuple[str, ...] = ("cxx_mm2", "cxy_mm2", "cxz_mm2", "cyy_mm2", "cyz_mm2", "czz_mm2")
_COV_INDEX = ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))
_ALLOWED = (*COLUMNS, *COV_COLUMNS, "name")


@dataclass(frozen=True, eq=False)
class PointSet:
    """Points read from a point file.

    Attributes:
        points: ``(N, 3)`` positions, m, in the file's frame.
        cov: ``(N, 3, 3)`` covariances, m^2, or ``None``.
        names: ``N`` point names, or ``None`` without a ``name`` column.
        metadata: the ``# key: value`` header items.
    """

    points: Array
    cov: Array | None = None
    names: tuple[str, ...] | None = None
    metadata: dict[str, str] = field(default_factory=dict)

    @property
    def n_points(self) -> int:
        """Number of points ``N``."""
        return int(self.points.shape[0])


def _header(lines: list[str], path: Path) -> tuple[dict[str, str], int]:
    meta: dict[str, str] = {}
    items, i = header_items(lines)
    for item in items:
        if not item.has_colon:
            raise PointsFileError(
                f"{path}: line {item.line}: header item {item.text!r} is not 'key: value'"
            )
        meta[item.key] = item.value
    if i >= len(lines):
        raise PointsFileError(f"{path}: no column header line (x_mm,y_mm,z_mm)")
    return meta, i


def _columns(header: list[str], path: Path, line: int) -> dict[str, int]:
    cols: dict[str, int] = {}
    for j, name in enumerate(header):
        where = f"{path}: line {line}, column {j + 1} {name!r}"
        if name not in _ALLOWED:
            raise PointsFileError(
                f"{where}: unknown column; allowed: {', '.join(_ALLOWED)} (unit in the name)"
            )
        if name in cols:
            raise PointsFileError(f"{where}: duplicate column (also column {cols[name] + 1})")
        cols[name] = j
    missing = [c for c in COLUMNS if c not in cols]
    if missing:
        raise PointsFileError(f"{path}: line {line}: missing column(s) {', '.join(missing)}")
    cov_given = [c for c in COV_COLUMNS if c in cols]
    if cov_given and len(cov_given) != len(COV_COLUMNS):
        absent = [c for c in COV_COLUMNS if c not in cols]
        raise PointsFileError(
            f"{path}: line {line}: covariance needs all six columns; missing {', '.join(absent)}"
        )
    return cols


def _number(cell: str, where: str) -> float:
    return decimal_number(cell, where, PointsFileError)


def load_points(path: str | os.PathLike[str]) -> PointSet:
    """Read a point file (module docstring) strictly.

    Args:
        path: the CSV file.

    Returns:
        The :class:`PointSet` in m and m^2.

    Raises:
        PointsFileError: unreadable file; unknown, duplicate or missing columns; a line with
            the wrong number of cells; a cell that is not a finite number or is beyond a
            plausible magnitude; a covariance that is not symmetric positive definite;
            duplicate names; no points.
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        reason = getattr(exc, "strerror", None) or str(exc)
        raise PointsFileError(f"cannot read point file {p}: {reason}") from exc
    lines = text.splitlines()
    meta, start = _header(lines, p)
    header = [h.strip() for h in next(csv.reader([lines[start]]))]
    cols = _columns(header, p, start + 1)
    has_cov = COV_COLUMNS[0] in cols
    pts, covs, names = [], [], []
    for k, row in enumerate(csv.reader(lines[start + 1 :])):
        line = start + 2 + k
        if not any(c.strip() for c in row):
            continue
        if len(row) != len(header):
            raise PointsFileError(
                f"{p}: line {line}: {len(row)} cells, the header has {len(header)}"
            )

        def cell(name: str, kind: str, _row: list[str] = row, _line: int = line) -> float:
            where = f"{p}: line {_line}, column {name}"
            value = _number(_row[cols[name]], where)
            unit = name.rsplit("_", 1)[1]
            scale = {"mm": 1e-3, "mm2": 1e-6}[unit]
            check_magnitude(
                value * scale, scale, kind, unit, _row[cols[name]], where, PointsFileError
            )
            return value

        pts.append([cell(c, "length") for c in COLUMNS])
        if has_cov:
            c = np.empty((3, 3))
            for name, (a, b) in zip(COV_COLUMNS, _COV_INDEX, strict=True):
                c[a, b] = c[b, a] = cell(name, "area")
            if np.linalg.eigvalsh(c)[0] <= 0:
                raise PointsFileError(
                    f"{p}: line {line}, columns {COV_COLUMNS[0]}..{COV_COLUMNS[-1]}: the "
                    "covariance is not positive definite"
                )
            covs.append(c)
        if "name" in cols:
            name = row[cols["name"]].strip()
            if name in names:
                raise PointsFileError(f"{p}: line {line}, column name: duplicate name {name!r}")
            names.append(name)
    if not pts:
        raise PointsFileError(f"{p}: no points after the column header")
    return PointSet(
        points=np.array(pts) * MM,
        cov=np.array(covs) * MM2 if has_cov else None,
        names=tuple(names) if "name" in cols else None,
        metadata=meta,
    )


def save_points(
    path: str | os.PathLike[str],
    points: ArrayLike,
    *,
    cov: ArrayLike | None = None,
    names: tuple[str, ...] | list[str] | None = None,
    metadata: dict[str, str] | None = None,
) -> Path:
    """Write points (m) and optional covariances (m^2) as a point file, atomically.

    Returns:
        The path written.

    Raises:
        PointsFileError: shapes that do not match, or names with commas or newlines.
    """
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise PointsFileError(f"points must be (N, 3) m, got shape {pts.shape}")
    c = None if cov is None else np.asarray(cov, dtype=np.float64)
    if c is not None and c.shape != (pts.shape[0], 3, 3):
        raise PointsFileError(f"cov must be ({pts.shape[0]}, 3, 3) m^2, got shape {c.shape}")
    if names is not None and (
        len(names) != pts.shape[0] or any("," in n or "\n" in n for n in names)
    ):
        raise PointsFileError(f"names must be {pts.shape[0]} texts without commas or newlines")
    buf = io.StringIO()
    for key, value in (metadata or {}).items():
        buf.write(f"# {key}: {value}\n")
    header = (["name"] if names is not None else []) + list(COLUMNS)
    header += list(COV_COLUMNS) if c is not None else []
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(header)
    for k in range(pts.shape[0]):
        row = ([names[k]] if names is not None else []) + [repr(float(to_mm(v))) for v in pts[k]]
        if c is not None:
            row += [repr(float(c[k, a, b] * MM2_PER_M2)) for a, b in _COV_INDEX]
        writer.writerow(row)
    return atomic_write_text(Path(path), buf.getvalue())
