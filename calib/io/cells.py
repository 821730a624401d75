"""Strict readers shared by every CSV format of ``calib``: numeric cells and header items.

:func:`header_items` is the one reader of the ``# key: value`` lines before a file's column
header (datasets, point files, robot tables); each format judges the items it gets (allowed
keys, duplicates) with its own error.

A cell must be a plain decimal number as the writers write it: ``float()`` alone would also take
``"1_0"``, ``"nan"``, ``"infinity"`` and non-ASCII digits, none of which belongs in a data file.
A ``# key: value`` header item whose value holds another key the reader interprets (``# name:
x # tool: ...``, two items run together on one line) is refused: read as text, it would drop
the second item without a word.

A number must also be of a plausible magnitude for a robot cell (:func:`check_magnitude`): a
length within 1 km, a joint angle within four turns, a covariance entry within (1 km)^2. A cell
is a few metres across and a joint turns at most a few times, so a larger value is a corrupt
cell or a unit slip (and a 1e308 would overflow a fit's sums of squares to inf).
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable
from dataclasses import dataclass

__all__ = [
    "MAX_AREA_M2",
    "MAX_JOINT_ANGLE_RAD",
    "MAX_LENGTH_M",
    "HeaderItem",
    "check_magnitude",
    "decimal_number",
    "header_items",
    "refuse_swallowed_keys",
]

_NUMBER_RE = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_NON_FINITE = {"nan", "+nan", "-nan", "inf", "+inf", "-inf", "infinity", "+infinity", "-infinity"}


#: Largest plausible magnitudes, SI (module docstring).
MAX_LENGTH_M = 1e3
MAX_JOINT_ANGLE_RAD = 4 * 2 * math.pi
MAX_AREA_M2 = MAX_LENGTH_M**2

_MAGNITUDES = {
    "length": (MAX_LENGTH_M, "1 km", "a position"),
    "angle": (MAX_JOINT_ANGLE_RAD, "four turns", "a joint angle"),
    "area": (MAX_AREA_M2, "(1 km)^2", "a covariance entry"),
}


def check_magnitude(
    value: float, scale: float, kind: str, unit: str, cell: str, where: str, error: type[Exception]
) -> None:
    """Refuse a value beyond its plausible magnitude (module docstring), naming the cell.

    Args:
        value: the value in SI units (m, rad, m^2).
        scale: the column's unit in SI (``1e-3`` for mm).
        kind: ``"length"``, ``"angle"`` or ``"area"``.
        unit: the column's unit as the file names it (``mm``, ``deg``, ``mm2``).
        cell: the cell's text.
        where: file, line and column, for the message.
        error: the format's error class.
    """
    bound, words, what = _MAGNITUDES[kind]
    if abs(value) > bound:
        raise error(
            f"{where}: {cell.strip()} {unit} is beyond +-{bound / scale:.6g} {unit} ({words}), "
            f"not {what} of a robot cell: a corrupt cell or a unit slip?"
        )


def decimal_number(cell: str, where: str, error: type[Exception]) -> float:
    """One finite decimal number from ``cell``, or ``error`` naming ``where`` and the cell."""
    text = cell.strip()
    if text.lower() in _NON_FINITE:
        raise error(f"{where}: {cell!r} is not finite")
    if not _NUMBER_RE.fullmatch(text):
        raise error(f"{where}: {cell!r} is not a number")
    value = float(text)
    if not math.isfinite(value):
        raise error(f"{where}: {cell!r} is not finite (out of the float range)")
    return value


def refuse_swallowed_keys(
    key: str, value: str, interpreted: Iterable[str], where: str, error: type[Exception]
) -> None:
    """Refuse a ``key: value`` header item whose value holds another interpreted key.

    ``interpreted`` are the keys the reader acts on; one of them followed by ``:`` inside
    ``value`` raises ``error`` naming ``where`` (the module docstring says why).
    """
    swallowed = [k for k in interpreted if k != key and f"{k}:" in value]
    if swallowed:
        raise error(
            f"{where}: header item {key!r} holds {swallowed[0] + ':'!r} in its value: two items "
            "on one line? put each 'key: value' on its own line"
        )


@dataclass(frozen=True)
class HeaderItem:
    """One ``# key: value`` line before the column header.

    Attributes:
        line: its 1-based line number.
        text: the line without its leading ``#`` characters, stripped.
        key: the text before the first ``:``, stripped (all of ``text`` without a ``:``).
        value: the text after the first ``:``, stripped (empty without a ``:``).
        has_colon: whether the line holds a ``:`` at all.
    """

    line: int
    text: str
    key: str
    value: str
    has_colon: bool


def header_items(lines: list[str]) -> tuple[list[HeaderItem], int]:
    """The header items of a file's ``lines`` and the index of its first other line.

    Header lines start with ``#``; blank lines among them are skipped. The returned index is the
    column header's, ``len(lines)`` if the file holds no other line.
    """
    items: list[HeaderItem] = []
    i = 0
    while i < len(lines) and (lines[i].startswith("#") or not lines[i].strip()):
        text = lines[i].lstrip("#").strip()
        i += 1
        if not text:
            continue
        key, sep, value = text.partition(":")
        items.append(HeaderItem(i, text, key.strip(), value.strip(), bool(sep)))
    return items, i
