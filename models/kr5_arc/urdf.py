"""The KR 5 arc as URDF, written with yourdfpy from the same builder as the MJCF.

Link frames equal the MJCF body frames; inertias are the ones MuJoCo computes from the shapes
and masses. Written by :mod:`models.kr5_arc.generate`, which re-exports :func:`urdf_text`.
"""

from __future__ import annotations

import io

import mujoco
import numpy as np
import yourdfpy
from numpy.typing import NDArray

from calib import transforms as tf
from calib.units import to_rad
from models.kr5_arc.description import FIXTURE_TARGETS, JOINT_LIMITS
from models.kr5_arc.mjcf import build_spec, frame_z_along, nominal_link_transforms
from models.kr5_arc.shapes import (
    BODY_SHAPES,
    PHOTO_TARGET_RADIUS,
    PHOTO_TARGET_THICKNESS,
    SMR_RADIUS,
    Shape,
)

__all__ = ["AXIS_SPEEDS_DEG_S", "EFFORT_LIMITS_NM", "urdf_text"]

Array = NDArray[np.float64]

#: Maximum axis speeds A1..A6 of the KR 5 arc (KUKA data sheet), deg/s; URDF velocity limits.
AXIS_SPEEDS_DEG_S = (154.0, 154.0, 228.0, 343.0, 384.0, 721.0)
#: URDF effort limits (N m): an estimate, about twice the peak gravity torque of each joint.
EFFORT_LIMITS_NM = (800.0, 900.0, 450.0, 60.0, 50.0, 30.0)


def _urdf_geometry(shape: Shape) -> tuple[Array, yourdfpy.Geometry]:
    """URDF origin and geometry of a shape; capsules become cylinders of the same segment."""
    if shape.kind == "box":
        return tf.translation(shape.start), yourdfpy.Geometry(
            box=yourdfpy.Box(size=2.0 * np.asarray(shape.size))
        )
    a, b = np.asarray(shape.start), np.asarray(shape.end)
    origin = tf.homogeneous(frame_z_along(b - a), 0.5 * (a + b))
    cyl = yourdfpy.Cylinder(radius=float(shape.size[0]), length=float(np.linalg.norm(b - a)))
    return origin, yourdfpy.Geometry(cylinder=cyl)


def _urdf_link(name: str, model: mujoco.MjModel, shapes: tuple[Shape, ...]) -> yourdfpy.Link:
    body = model.body(name)
    inertial = None
    if body.mass[0] > 0:
        inertial = yourdfpy.Inertial(
            origin=tf.homogeneous(tf.quaternion_to_matrix(body.iquat), body.ipos),
            mass=float(body.mass[0]),
            inertia=np.diag(body.inertia),
        )
    visuals, collisions = [], []
    for k, shape in enumerate(shapes):
        origin, geometry = _urdf_geometry(shape)
        material = yourdfpy.Material(
            name=f"{name}_material{k}", color=yourdfpy.Color(rgba=np.asarray(shape.rgba))
        )
        visuals.append(
            yourdfpy.Visual(
                name=f"{name}_visual{k}", origin=origin, geometry=geometry, material=material
            )
        )
        collisions.append(
            yourdfpy.Collision(name=f"{name}_collision{k}", origin=origin, geometry=geometry)
        )
    return yourdfpy.Link(name=name, inertial=inertial, visuals=visuals, collisions=collisions)


def urdf_text() -> str:
    """``kr5_arc.urdf``: links ``base, link1..link6, flange, fixture`` and one link per target.

    Link frames equal the MJCF body frames; ``joint_i`` has origin ``L_{i-1}`` and axis ``z``.
    """
    model = build_spec(scene=False).compile()
    links_t = nominal_link_transforms()
    links = [_urdf_link(n, model, BODY_SHAPES[n]) for n in ("base",)]
    joints = []
    speeds = to_rad(np.array(AXIS_SPEEDS_DEG_S))
    for i in range(6):
        name = f"link{i + 1}"
        links.append(_urdf_link(name, model, BODY_SHAPES[name]))
        joints.append(
            yourdfpy.Joint(
                name=f"joint{i + 1}",
                type="revolute",
                parent="base" if i == 0 else f"link{i}",
                child=name,
                origin=np.eye(4) if i == 0 else links_t[i - 1],
                axis=np.array([0.0, 0.0, 1.0]),
                limit=yourdfpy.Limit(
                    effort=EFFORT_LIMITS_NM[i],
                    velocity=float(speeds[i]),
                    lower=float(JOINT_LIMITS[i, 0]),
                    upper=float(JOINT_LIMITS[i, 1]),
                ),
            )
        )
    links.append(yourdfpy.Link(name="flange"))
    joints.append(
        yourdfpy.Joint(
            name="flange_joint", type="fixed", parent="link6", child="flange", origin=links_t[5]
        )
    )
    links.append(_urdf_link("fixture", model, BODY_SHAPES["fixture"]))
    joints.append(
        yourdfpy.Joint(
            name="fixture_joint", type="fixed", parent="flange", child="fixture", origin=np.eye(4)
        )
    )
    for target in FIXTURE_TARGETS:
        if target.kind == "smr":
            geometry = yourdfpy.Geometry(sphere=yourdfpy.Sphere(radius=SMR_RADIUS))
        else:
            geometry = yourdfpy.Geometry(
                cylinder=yourdfpy.Cylinder(
                    radius=PHOTO_TARGET_RADIUS, length=PHOTO_TARGET_THICKNESS
                )
            )
        links.append(
            yourdfpy.Link(
                name=target.name,
                visuals=[yourdfpy.Visual(name=f"{target.name}_visual", geometry=geometry)],
            )
        )
        origin = tf.homogeneous(frame_z_along(np.asarray(target.normal)), target.offset)
        joints.append(
            yourdfpy.Joint(
                name=f"{target.name}_joint",
                type="fixed",
                parent="fixture",
                child=target.name,
                origin=origin,
            )
        )
    robot = yourdfpy.Robot(name="kr5_arc", links=links, joints=joints)
    urdf = yourdfpy.URDF(
        robot=robot,
        build_scene_graph=False,
        load_meshes=False,
        filename_handler=yourdfpy.filename_handler_null,
    )
    buf = io.BytesIO()
    urdf.write_xml().write(buf, xml_declaration=True, pretty_print=True, encoding="utf-8")
    return buf.getvalue().decode("utf-8")
