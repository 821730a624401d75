"""A robot table's content apart from its file form: the format tags, the columns, the rows.

:class:`RobotTable`, the poses in mm and degrees and the joint rows <-> :class:`KinematicModel`,
shared by the JSON form (:mod:`calib.io.robot_table`) and the CSV form (``_robot_table_csv.py``);
the format is described in :mod:`calib.io.robot_table`, which exports these names.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from calib import transforms as tf
from calib.io.errors import RobotTableError
from calib.kinematics import KinematicModel
from calib.units import MM, MM_PER_M, to_deg, to_rad

__all__ = [
    "COLUMNS",
    "FORMAT",
    "POSE_KEYS",
    "VERSION",
    "RobotTable",
    "check_row",
    "model_from_rows",
    "pose_from_mm_deg",
    "pose_to_mm_deg",
    "rows_from_model",
]

Array = NDArray[np.float64]

#: The ``format`` tag of robot-table files.
FORMAT = "robcal-robot-table"
#: The format version this module reads and writes.
VERSION = 1
#: The joint-row columns, in file order.
COLUMNS: tuple[str, ...] = (
    "joint",
    "theta_deg",
    "d_mm",
    "a_mm",
    "alpha_deg",
    "beta_deg",
    "row",
    "lower_deg",
    "upper_deg",
)
#: The keys of a pose (base, tool).
POSE_KEYS: tuple[str, ...] = ("x_mm", "y_mm", "z_mm", "roll_deg", "pitch_deg", "yaw_deg")


@dataclass(frozen=True, eq=False)
class RobotTable:
    """A kinematic model and the measured point on its flange, as read from a table file.

    Attributes:
        model: the arm (SI units inside).
        target_offset: ``(3,)`` measured point in the flange frame, m; ``None`` if not given.
    """

    model: KinematicModel
    target_offset: Array | None = None


# ----------------------------------------------------------------------------- poses
def pose_to_mm_deg(transform: ArrayLike) -> dict[str, float]:
    """A rigid transform as ``x_mm ... yaw_deg`` (URDF roll-pitch-yaw, ``Rz Ry Rx``)."""
    t = np.asarray(transform, dtype=np.float64)
    values = (*(t[:3, 3] * MM_PER_M), *to_deg(tf.matrix_to_rpy(t[:3, :3])))
    return {k: float(v) + 0.0 for k, v in zip(POSE_KEYS, values, strict=True)}  # no -0.0


def pose_from_mm_deg(pose: Mapping[str, float]) -> Array:
    """The ``(4, 4)`` transform of a pose given as :data:`POSE_KEYS` (mm, deg)."""
    rpy = to_rad(np.array([pose["roll_deg"], pose["pitch_deg"], pose["yaw_deg"]]))
    xyz = np.array([pose["x_mm"], pose["y_mm"], pose["z_mm"]]) * MM
    return tf.homogeneous(tf.rpy_to_matrix(rpy), xyz)


# ----------------------------------------------------------------------------- rows <-> model
def rows_from_model(model: KinematicModel) -> list[dict[str, Any]]:
    """The model's joint rows as :data:`COLUMNS` dictionaries (mm, deg).

    The D-H part is :meth:`KinematicModel.dh_table_mm_deg`; each row adds its kind and limits.
    """
    rows = model.dh_table_mm_deg()
    for row, hayati, (lo, hi) in zip(rows, model.hayati, model.joint_limits, strict=True):
        row["row"] = "hayati" if hayati else "dh"
        row["lower_deg"] = float(to_deg(lo))
        row["upper_deg"] = float(to_deg(hi))
    return rows


def model_from_rows(
    rows: Sequence[Mapping[str, Any]],
    base: Array | None,
    tool: Array | None,
    name: str,
    where: str,
) -> KinematicModel:
    """The model of checked joint rows (mm, deg); ``where`` prefixes the error message.

    Raises:
        RobotTableError: the rows do not make a valid :class:`KinematicModel`.
    """
    dh = [
        [
            math.radians(r["theta_deg"]),
            r["d_mm"] * MM,
            r["a_mm"] * MM,
            math.radians(r["alpha_deg"]),
        ]
        for r in rows
    ]
    try:
        return KinematicModel(
            dh=np.array(dh),
            beta=to_rad(np.array([r["beta_deg"] for r in rows])),
            hayati=tuple(r["row"] == "hayati" for r in rows),
            base=base,
            tool=tool,
            joint_limits=to_rad(np.array([[r["lower_deg"], r["upper_deg"]] for r in rows])),
            name=name,
        )
    except ValueError as exc:
        raise RobotTableError(f"{where}: {exc}") from exc


def check_row(row: Mapping[str, Any], index: int, where: str) -> None:
    """Check row ``index`` (0-based): joint number in order, row kind, finite numbers, limits.

    Raises:
        RobotTableError: naming ``where`` and the column.
    """
    if row["joint"] != index + 1:
        raise RobotTableError(
            f"{where}, column joint: expected joint {index + 1}, got {row['joint']}"
        )
    if row["row"] not in ("dh", "hayati"):
        raise RobotTableError(f"{where}, column row: {row['row']!r} is neither 'dh' nor 'hayati'")
    for key in COLUMNS:
        if key not in ("joint", "row") and not math.isfinite(row[key]):
            raise RobotTableError(f"{where}, column {key}: {row[key]!r} is not a finite number")
    if not row["lower_deg"] < row["upper_deg"]:
        raise RobotTableError(
            f"{where}, columns lower_deg/upper_deg: lower {row['lower_deg']} is not below "
            f"upper {row['upper_deg']}"
        )
