"""The strict reader of calibration-dataset CSV files (format in :mod:`calib.io.dataset`).

Every column name is one known quantity in one unit, each quantity at most once; the file is
UTF-8; every cell is a finite decimal number (:func:`calib.io.cells.decimal_number`); a header key
appears once and a near miss of one the reader uses is refused. Any violation is a
:class:`DatasetError` (public in :mod:`calib.io.dataset`) naming the file, the line and the column.
The unit tables here are shared with the writer, :meth:`calib.io.dataset.Dataset.to_csv`.
"""

from __future__ import annotations

import csv
import difflib
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from calib.io.cells import (
    check_magnitude,
    decimal_number,
    header_items,
    refuse_swallowed_keys,
)
from calib.io.errors import DatasetError

__all__: list[str] = []

Array = NDArray[np.float64]

_COV_KEYS = ("cxx", "cxy", "cxz", "cyy", "cyz", "czz")

_COV_INDEX = ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))

_LEN_SCALE = {"mm": 1e-3, "m": 1.0}

_AREA_SCALE = {"mm2": 1e-6, "m2": 1.0}

_ANG_SCALE = {"deg": np.pi / 180.0, "rad": 1.0}


_Q_RE = re.compile(r"^q([1-9][0-9]*)_(deg|rad)$")

_Q_LOOSE_RE = re.compile(r"^q([0-9]+)_(deg|rad)$")

_P_RE = re.compile(r"^([xyz])_(mm|m)$")

_C_RE = re.compile(r"^(cxx|cxy|cxz|cyy|cyz|czz)_(mm2|m2)$")


def _number(cell: str, where: str) -> float:
    """One finite decimal number, or a :class:`DatasetError` naming ``where``."""
    return decimal_number(cell, where, DatasetError)


def _parse_numbers(text: str, what: str, count: int) -> list[float]:
    cells = [v for v in re.split(r"[,\s]+", text.strip()) if v]
    if len(cells) != count:
        raise DatasetError(f"{what}: expected {count} numbers, got {len(cells)} ({text!r})")
    return [_number(c, what) for c in cells]


def _read_text(p: Path) -> str:
    """The file as text: UTF-8 (a leading byte-order mark is dropped), else an error."""
    try:
        raw = p.read_bytes()
    except OSError as exc:
        raise DatasetError(f"cannot read dataset file {p}: {exc}") from exc
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw.count(b"\n", 0, exc.start) + 1
        col = exc.start - (raw.rfind(b"\n", 0, exc.start) + 1) + 1
        raise DatasetError(
            f"{p}: line {line}, byte {col}: {raw[exc.start : exc.start + 1]!r} is not UTF-8 "
            "(a Latin-1 or Windows-1252 file?); save the file as UTF-8"
        ) from exc


def _split_row(line: str, where: str) -> list[str]:
    try:
        rows = list(csv.reader([line]))
    except csv.Error as exc:
        raise DatasetError(f"{where}: not a CSV row ({exc})") from exc
    return rows[0] if rows else []


def _read_metadata(p: Path, lines: list[str]) -> tuple[dict[str, str], int]:
    """``# key: value`` items before the column header; returns them and the header's index."""
    meta: dict[str, str] = {}
    items, i = header_items(lines)
    for item in items:
        n, line, k, v = item.line, item.text, item.key, item.value
        if not item.has_colon:
            raise DatasetError(f"{p}: line {n}: header item {line!r} is not 'key: value'")
        if not k:
            raise DatasetError(f"{p}: line {n}: header item {line!r} has an empty key")
        if k in meta:
            raise DatasetError(f"{p}: line {n}: header item {k!r} given twice")
        refuse_swallowed_keys(k, v, _HEADER_KEYS, f"{p}: line {n}", DatasetError)
        meta[k] = v
    if i >= len(lines):
        raise DatasetError(f"{p}: no column header line (q1_deg,..., x_mm, y_mm, z_mm)")
    return meta, i


@dataclass
class _Columns:
    names: list[str]
    q: dict[int, tuple[int, float]] = field(default_factory=dict)
    p: dict[str, tuple[int, float]] = field(default_factory=dict)
    c: dict[str, tuple[int, float]] = field(default_factory=dict)
    sensor: int | None = None


def _claim(table: dict, key: Any, j: int, scale: float, names: list[str], where: str) -> None:
    if key in table:
        raise DatasetError(
            f"{where}: columns {names[table[key][0]]!r} and {names[j]!r} give the same "
            "quantity: given twice (in two units); keep one"
        )
    table[key] = (j, scale)


def _read_columns(p: Path, header: list[str], line_no: int, n_joints: int | None) -> _Columns:
    where = f"{p}: line {line_no} (column header)"
    names = [h.strip() for h in header]
    cols = _Columns(names)
    for j, h in enumerate(names):
        if not h:
            raise DatasetError(
                f"{where}: column {j + 1} has an empty name"
                + (" (a trailing comma?)" if j == len(names) - 1 else "")
            )
        if names.index(h) != j:
            raise DatasetError(
                f"{where}: duplicate column {h!r} (columns {names.index(h) + 1}, {j + 1})"
            )
        if m := _Q_RE.match(h):
            _claim(cols.q, int(m.group(1)), j, _ANG_SCALE[m.group(2)], names, where)
        elif _Q_LOOSE_RE.match(h):
            raise DatasetError(
                f"{where}: column {h!r}: joints are numbered from 1 without leading zeros "
                "(q1_deg, q2_deg, ...)"
            )
        elif m := _P_RE.match(h):
            _claim(cols.p, m.group(1), j, _LEN_SCALE[m.group(2)], names, where)
        elif m := _C_RE.match(h):
            _claim(cols.c, m.group(1), j, _AREA_SCALE[m.group(2)], names, where)
        elif h == "sensor":
            cols.sensor = j
        else:
            raise DatasetError(
                f"{where}: unknown column {h!r}; allowed: q<i>_deg|q<i>_rad, x|y|z_mm|_m, "
                "cxx..czz_mm2|_m2, sensor (the unit is part of the name)"
            )
    if not cols.q:
        raise DatasetError(f"{where}: no joint columns (q1_deg.. or q1_rad..)")
    n = max(cols.q) if n_joints is None else n_joints
    if n_joints is not None and max(cols.q) > n_joints:
        extra = [names[cols.q[k][0]] for k in sorted(cols.q) if k > n_joints]
        raise DatasetError(f"{where}: columns {extra}: the model has only {n_joints} joints")
    missing = [f"q{k}_deg|_rad" for k in range(1, n + 1) if k not in cols.q]
    missing += [f"{c}_mm|_m" for c in "xyz" if c not in cols.p]
    if missing:
        raise DatasetError(f"{where}: missing columns {missing}")
    if cols.c and len(cols.c) != 6:
        raise DatasetError(
            f"{where}: covariance needs all six columns cxx, cxy, cxz, cyy, cyz, czz; "
            f"missing {[c for c in _COV_KEYS if c not in cols.c]}"
        )
    return cols


def _read_fields(path: str | os.PathLike[str], n_joints: int | None) -> dict[str, Any]:
    """The checked fields of a :class:`calib.io.dataset.Dataset` from a CSV file, SI units.

    Args:
        path: the CSV file (format in :mod:`calib.io.dataset`).
        n_joints: the model's joint count, or ``None`` to take it from the columns.

    Raises:
        DatasetError: see :func:`calib.io.dataset.load_csv`.
    """
    p = Path(path)
    lines = [ln[:-1] if ln.endswith("\r") else ln for ln in _read_text(p).split("\n")]
    meta, i = _read_metadata(p, lines)
    cols = _read_columns(p, _split_row(lines[i], f"{p}: line {i + 1}"), i + 1, n_joints)
    width, n = len(cols.names), max(cols.q)
    q_rows, p_rows, c_rows, sensors = [], [], [], []
    for k in range(i + 1, len(lines)):
        if not lines[k].strip():
            continue
        where = f"{p}: line {k + 1}"
        row = _split_row(lines[k], where)
        if len(row) != width:
            hint = " (a trailing comma?)" if len(row) == width + 1 and not row[-1].strip() else ""
            raise DatasetError(f"{where} has {len(row)} cells, the header has {width}{hint}")

        def num(j: int, scale: float, kind: str, _row: list[str] = row, _at: str = where) -> float:
            at = f"{_at}, column {cols.names[j]}"
            value = _number(_row[j], at) * scale
            unit = cols.names[j].rsplit("_", 1)[1]
            check_magnitude(value, scale, kind, unit, _row[j], at, DatasetError)
            return value

        q_rows.append([num(j, s, "angle") for j, s in (cols.q[a] for a in range(1, n + 1))])
        p_rows.append([num(j, s, "length") for j, s in (cols.p[a] for a in "xyz")])
        if cols.c:
            c_rows.append([num(j, s, "area") for j, s in (cols.c[a] for a in _COV_KEYS)])
        if cols.sensor is not None:
            sensors.append(row[cols.sensor].strip())
    if not q_rows:
        raise DatasetError(f"{p}: no data rows")
    cov = None
    if cols.c:
        c6 = np.array(c_rows)
        cov = np.empty((len(c_rows), 3, 3))
        for a, (r, c) in enumerate(_COV_INDEX):
            cov[:, r, c] = cov[:, c, r] = c6[:, a]
    return {
        "q": np.array(q_rows),
        "points": np.array(p_rows),
        "cov": cov,
        "target_offset": _target_offset(p, meta, lines),
        "frame": meta.pop("frame", "base"),
        "sensor": tuple(sensors) if cols.sensor is not None else None,
        "metadata": meta,
    }


#: Header keys the reader interprets; any other key is kept as free metadata, unless it is one
#: of these misspelt (a typo would silently drop the target offset or the frame).
_HEADER_KEYS = ("target_offset_mm", "target_offset_m", "frame")


def _check_header_spelling(p: Path, meta: dict[str, str], lines: list[str]) -> None:
    """Refuse a header key that is a near miss of one the reader interprets."""
    for key in meta:
        if key in _HEADER_KEYS or key.startswith("target_offset"):
            continue
        near = difflib.get_close_matches(key, _HEADER_KEYS, n=1, cutoff=0.8)
        if near:
            line = next(
                (k + 1 for k, ln in enumerate(lines) if ln.startswith("#") and key in ln), 0
            )
            raise DatasetError(
                f"{p}: line {line}: header {key!r} looks like a misspelt {near[0]!r}; "
                "correct it (a free metadata key must not be this close to one the reader uses)"
            )


def _target_offset(p: Path, meta: dict[str, str], lines: list[str]) -> Array | None:
    """The ``target_offset_mm`` / ``_m`` header item (removed from ``meta``), m."""
    _check_header_spelling(p, meta, lines)
    found = [k for k in meta if k.startswith("target_offset")]
    if len(found) > 1:
        raise DatasetError(f"{p}: target_offset given twice ({found}); keep one")
    if not found:
        return None
    key = found[0]
    scale = {"target_offset_mm": 1e-3, "target_offset_m": 1.0}.get(key)
    line = next(k + 1 for k, ln in enumerate(lines) if ln.startswith("#") and key in ln)
    if scale is None:
        raise DatasetError(
            f"{p}: line {line}: header {key!r}: use target_offset_mm or target_offset_m"
        )
    where = f"{p}: line {line}: header {key}"
    values = [v * scale for v in _parse_numbers(meta.pop(key), where, 3)]
    for v in values:
        unit = key.rsplit("_", 1)[1]
        check_magnitude(v, scale, "length", unit, f"{v / scale:g}", where, DatasetError)
    return np.array(values)
