"""What both sub-commands share: the output folder, the model argument, number formatting.

The shipped robots are package data in ``calib/robots/`` (``<name>.json`` robot tables, written
by ``models/<name>/generate.py``), read with :mod:`importlib.resources`.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from calib import transforms as tf
from calib.cli.errors import InputError
from calib.io.robot_table import RobotTableError, load_table
from calib.io.urdf import UrdfImportError, model_from_urdf
from calib.kinematics import KinematicModel
from calib.units import MM_PER_M, to_deg

__all__ = [
    "LoadedModel",
    "check_out_dir",
    "json_text",
    "jsonable",
    "load_model",
    "pose_text",
    "shipped_robots",
    "transform_mm",
]

Array = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class LoadedModel:
    """The nominal model named by ``--model``.

    Attributes:
        model: the arm (m, rad); its reference frame is the robot's base frame.
        target_offset: ``(3,)`` the measured point on the flange from the table, m, or None.
        source: what it was read from, for the report.
    """

    model: KinematicModel
    target_offset: Array | None
    source: str


def shipped_robots() -> tuple[str, ...]:
    """Names of the robot tables shipped in ``calib/robots/`` (``--model NAME``)."""
    folder = resources.files("calib").joinpath("robots")
    return tuple(sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".json")))


def load_model(spec: str, *, tip_link: str | None, base_link: str | None) -> LoadedModel:
    """The model named by ``--model``: a shipped robot, a robot table or a URDF.

    Raises:
        InputError: unknown name, missing file, unsupported suffix, a malformed file (the
            readers' messages name the line and column or key), URDF options on a table.
    """
    path = Path(spec)
    is_urdf = path.suffix.lower() == ".urdf"
    if (tip_link or base_link) and not is_urdf:
        raise InputError(f"--tip-link/--base-link apply to a .urdf model only, not {spec!r}")
    if spec in shipped_robots() and not path.exists():
        ref = resources.files("calib").joinpath("robots", f"{spec}.json")
        with resources.as_file(ref) as file:
            table = load_table(file)
        return LoadedModel(table.model, table.target_offset, f"{spec} (shipped with calib)")
    if not path.is_file():
        raise InputError(
            f"--model {spec!r}: no such file, and not a shipped robot "
            f"({', '.join(shipped_robots())})"
        )
    try:
        if is_urdf:
            model = model_from_urdf(path, base_link=base_link, tip_link=tip_link)
            where = f"{path} (URDF, {base_link or 'root'} to {tip_link or 'the only leaf'})"
            return LoadedModel(model, None, where)
        if path.suffix.lower() in (".json", ".csv"):
            table = load_table(path)
            return LoadedModel(table.model, table.target_offset, f"{path} (robot table)")
    except (RobotTableError, UrdfImportError) as exc:
        raise InputError(str(exc)) from None
    raise InputError(
        f"--model {spec!r}: cannot tell the format from the suffix; give a robot table "
        "(.json, .csv) or a URDF (.urdf)"
    )


def check_out_dir(out: str | os.PathLike[str]) -> Path:
    """Create ``out`` if needed and check that a file can be written in it.

    Raises:
        InputError: ``out`` is a file, is (or lies under) a dangling symbolic link, cannot be
            created, or is not writable.
    """
    path = Path(out)
    for link in (path, *path.parents):
        if link.is_symlink() and not link.exists():
            where = "is" if link == path else f"lies under {str(link)!r}, which is"
            raise InputError(
                f"--out {str(path)!r}: {where} a dangling symbolic link (to "
                f"{os.readlink(link)!r}, which does not exist); create the link's target "
                "folder, remove the link, or give another --out"
            )
    if path.exists() and not path.is_dir():
        raise InputError(f"--out {str(path)!r}: exists and is not a folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=path):
            pass
    except OSError as exc:
        raise InputError(f"--out {str(path)!r}: not writable ({exc.strerror or exc})") from None
    return path


def jsonable(value: Any) -> Any:
    """``value`` with arrays as lists and non-finite floats as strings (valid JSON)."""
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, np.generic):
        return jsonable(value.item())
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    return value


def json_text(doc: dict[str, Any]) -> str:
    """``doc`` as indented JSON text (:func:`jsonable`), with a final newline."""
    return json.dumps(jsonable(doc), indent=1, allow_nan=False) + "\n"


def transform_mm(transform: ArrayLike) -> list[list[float]]:
    """A ``(4, 4)`` transform with its translation in mm, as nested lists."""
    t = np.array(transform, dtype=np.float64)
    t[:3, 3] *= MM_PER_M
    return t.tolist()


def pose_text(transform: ArrayLike) -> str:
    """``translation (x, y, z) mm, rotation vector (rx, ry, rz) deg`` of a transform."""
    t = np.asarray(transform, dtype=np.float64)
    xyz = t[:3, 3] * MM_PER_M
    rv = to_deg(tf.matrix_to_rotvec(t[:3, :3]))
    return (
        f"translation ({xyz[0]:.3f}, {xyz[1]:.3f}, {xyz[2]:.3f}) mm, rotation vector "
        f"({rv[0]:.5f}, {rv[1]:.5f}, {rv[2]:.5f}) deg"
    )
