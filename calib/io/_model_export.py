"""A kinematic model as text for other tools: a D-H table in mm and degrees, MJCF and URDF.

The MJCF and URDF exports describe the calibrated kinematic chain with the standard library's
``xml.etree.ElementTree`` only. D-H row ``i`` is ``A_i(q) = Rz(q_i) S_i`` with the constant
``S_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i) Ry(beta_i)`` (``= A_i(0)``), so body/link ``i``
carries joint ``i`` about its local z axis and its child is placed at ``S_i``; the flange is at
``S_n tool`` in link ``n`` and a ``target`` site/link at the identified flange point. Link
masses and inertias are placeholders (1 kg, 0.01 kg m^2): the files are kinematic models.

All names are public in :mod:`calib.io.model_file`.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation

from calib import transforms as tf
from calib.io.files import atomic_write_text
from calib.kinematics import KinematicModel
from calib.units import MM_PER_M

__all__ = ["dh_table_csv", "dh_table_text", "to_mjcf", "to_urdf"]

Array = NDArray[np.float64]


def dh_table_text(model: KinematicModel, target_offset: ArrayLike | None = None) -> str:
    """The D-H table in mm and degrees (plus the flange point in mm), aligned text."""
    text = model.format_dh_table()
    if target_offset is not None:
        t = np.asarray(target_offset, dtype=float) * MM_PER_M
        text += f"\ntarget offset on the flange [mm]: {t[0]:.4f}, {t[1]:.4f}, {t[2]:.4f}"
    return text


def dh_table_csv(model: KinematicModel, path: str | os.PathLike[str]) -> Path:
    """Write the D-H table as CSV: ``joint,theta_deg,d_mm,a_mm,alpha_deg,beta_deg,row``."""
    lines = ["joint,theta_deg,d_mm,a_mm,alpha_deg,beta_deg,row"]
    for r, hay in zip(model.dh_table_mm_deg(), model.hayati, strict=True):
        lines.append(
            f"{r['joint']},{r['theta_deg']!r},{r['d_mm']!r},{r['a_mm']!r},"
            f"{r['alpha_deg']!r},{r['beta_deg']!r},{'hayati' if hay else 'dh'}"
        )
    return atomic_write_text(path, "\n".join(lines) + "\n")


def _static_parts(model: KinematicModel) -> Array:
    """``(n, 4, 4)`` constant parts ``S_i = A_i(q_i = 0)``."""
    return model.link_transforms(np.zeros((1, model.n_joints)))[0]


def _num(values: ArrayLike) -> str:
    return " ".join(repr(float(v)) for v in np.ravel(values))


def _pose_attrs(t: Array) -> dict[str, str]:
    return {"pos": _num(t[:3, 3]), "quat": _num(tf.matrix_to_quaternion(t[:3, :3]))}


def _pretty(root: ET.Element) -> str:
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="unicode") + "\n"


def to_mjcf(
    model: KinematicModel,
    target_offset: ArrayLike | None = None,
    *,
    name: str | None = None,
) -> str:
    """MJCF text of the calibrated kinematic chain (module docstring for the construction).

    Bodies ``link1..linkn`` carry hinge joints ``joint1..jointn`` (axis local z, ranges from
    ``joint_limits`` in radians), a body ``flange`` and, if given, a site ``target`` at the
    flange point.
    """
    root = ET.Element("mujoco", model=name or model.name)
    ET.SubElement(root, "compiler", angle="radian", autolimits="true")
    world = ET.SubElement(root, "worldbody")
    base = ET.SubElement(world, "body", name="base", **_pose_attrs(model.base))
    ET.SubElement(base, "geom", type="sphere", size="0.02", contype="0", conaffinity="0")
    static = _static_parts(model)
    parent = base
    for i in range(model.n_joints):
        attrs = {"name": f"link{i + 1}"}
        if i > 0:
            attrs.update(_pose_attrs(static[i - 1]))
        body = ET.SubElement(parent, "body", **attrs)
        ET.SubElement(body, "inertial", pos="0 0 0", mass="1", diaginertia="0.01 0.01 0.01")
        lo, hi = model.joint_limits[i]
        ET.SubElement(
            body,
            "joint",
            name=f"joint{i + 1}",
            type="hinge",
            axis="0 0 1",
            range=_num([lo, hi]),
        )
        ET.SubElement(body, "geom", type="sphere", size="0.015", contype="0", conaffinity="0")
        parent = body
    flange = ET.SubElement(parent, "body", name="flange", **_pose_attrs(static[-1] @ model.tool))
    if target_offset is not None:
        ET.SubElement(
            flange,
            "site",
            name="target",
            pos=_num(np.asarray(target_offset, dtype=float)),
            size="0.005",
        )
    return _pretty(root)


def _origin(parent: ET.Element, t: Array) -> None:
    rpy = Rotation.from_matrix(t[:3, :3]).as_euler("xyz")  # extrinsic x-y-z = URDF rpy
    ET.SubElement(parent, "origin", xyz=_num(t[:3, 3]), rpy=_num(rpy))


def to_urdf(
    model: KinematicModel,
    target_offset: ArrayLike | None = None,
    *,
    name: str | None = None,
) -> str:
    """URDF text of the calibrated kinematic chain.

    Links ``base_link, link1..linkn, flange`` (and ``target``), revolute joints
    ``joint1..jointn`` about local z with the model's limits (rad); ``rpy`` is the fixed-axis
    roll-pitch-yaw of each constant transform (``R = Rz(yaw) Ry(pitch) Rx(roll)``).
    """
    root = ET.Element("robot", name=(name or model.name).replace(" ", "_"))
    names = ["base_link"] + [f"link{i + 1}" for i in range(model.n_joints)] + ["flange"]
    if target_offset is not None:
        names.append("target")
    for k, ln in enumerate(names):
        link = ET.SubElement(root, "link", name=ln)
        if 1 <= k <= model.n_joints:
            inertial = ET.SubElement(link, "inertial")
            ET.SubElement(inertial, "origin", xyz="0 0 0", rpy="0 0 0")
            ET.SubElement(inertial, "mass", value="1")
            ET.SubElement(
                inertial, "inertia", ixx="0.01", ixy="0", ixz="0", iyy="0.01", iyz="0", izz="0.01"
            )
    static = _static_parts(model)
    for i in range(model.n_joints):
        j = ET.SubElement(root, "joint", name=f"joint{i + 1}", type="revolute")
        ET.SubElement(j, "parent", link=names[i])
        ET.SubElement(j, "child", link=names[i + 1])
        _origin(j, model.base if i == 0 else static[i - 1])
        ET.SubElement(j, "axis", xyz="0 0 1")
        lo, hi = model.joint_limits[i]
        ET.SubElement(
            j, "limit", lower=repr(float(lo)), upper=repr(float(hi)), effort="100", velocity="3"
        )
    j = ET.SubElement(root, "joint", name="flange_joint", type="fixed")
    ET.SubElement(j, "parent", link=f"link{model.n_joints}")
    ET.SubElement(j, "child", link="flange")
    _origin(j, static[-1] @ model.tool)
    if target_offset is not None:
        j = ET.SubElement(root, "joint", name="target_joint", type="fixed")
        ET.SubElement(j, "parent", link="flange")
        ET.SubElement(j, "child", link="target")
        _origin(j, tf.homogeneous(None, np.asarray(target_offset, dtype=float)))
    return '<?xml version="1.0"?>\n' + _pretty(root)
