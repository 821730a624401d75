"""Simple link shapes of the KUKA KR 5 arc (capsules, cylinders, boxes) and their masses.

Every shape is given in the frame of the body that carries it. The bodies follow the D-H
table (see :mod:`models.kr5_arc.description`):

* ``base``: the robot base frame (floor plane ``z = 0``, axis 1 along ``+z``);
* ``link_i`` (i = 1..6): D-H frame ``i-1`` turned by joint ``i`` about its ``z`` axis, so
  joint ``i`` is the body's ``z`` axis and the next joint sits at ``(a_i, 0, d_i)`` turned by
  ``Rx(alpha_i)``;
* ``flange``: D-H frame 6 (the flange face, ``z`` pointing out of the tool);
* ``fixture``: the measurement fixture on the flange, flange frame shifted by the fixture's
  mounting error.

The dimensions are read off the KR 5 arc data sheet drawing (reach 1411 mm, base footprint
about 330 mm square) and simplified to a few primitives per link; they are for display and for
ray-casting the sensors' lines of sight, not for dynamics beyond the masses. Each body's mass
(:data:`models.kr5_arc.description.LINK_MASSES`, arm total 127 kg) is spread over its shapes
in proportion to their volume, which gives MuJoCo a plausible inertia tensor.

Lengths in metres, masses in kilograms.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from models.kr5_arc.description import LINK_MASSES

__all__ = [
    "BODY_NAMES",
    "BODY_SHAPES",
    "FIXTURE_MASS",
    "PHOTO_TARGET_RADIUS",
    "PHOTO_TARGET_THICKNESS",
    "SMR_RADIUS",
    "Shape",
    "body_masses",
]


@dataclass(frozen=True)
class Shape:
    """One primitive in its body's frame.

    Attributes:
        kind: ``"capsule"``, ``"cylinder"`` (both from ``start`` to ``end``, radius
            ``size[0]``) or ``"box"`` (centre ``start``, half sizes ``size``; ``end`` unused).
        start: ``(3,)`` segment start or box centre, metres.
        end: ``(3,)`` segment end, metres (equal to ``start`` for a box).
        size: radius ``(r,)`` of a capsule or cylinder, or half sizes ``(hx, hy, hz)`` of a box.
        rgba: display colour.
    """

    kind: str
    start: tuple[float, float, float]
    end: tuple[float, float, float]
    size: tuple[float, ...]
    rgba: tuple[float, float, float, float] = (1.0, 0.45, 0.0, 1.0)

    def volume(self) -> float:
        """Volume in m^3 (capsule: cylinder plus sphere; box: ``8 hx hy hz``)."""
        if self.kind == "box":
            return float(8.0 * np.prod(self.size))
        r = self.size[0]
        length = float(np.linalg.norm(np.subtract(self.end, self.start)))
        vol = np.pi * r**2 * length
        if self.kind == "capsule":
            vol += 4.0 / 3.0 * np.pi * r**3
        return float(vol)


_ORANGE = (1.0, 0.45, 0.0, 1.0)
_DARK = (0.2, 0.2, 0.22, 1.0)
_ALU = (0.75, 0.75, 0.78, 1.0)


def _cap(a: tuple[float, float, float], b: tuple[float, float, float], r: float) -> Shape:
    return Shape("capsule", a, b, (r,), _ORANGE)


def _cyl(
    a: tuple[float, float, float],
    b: tuple[float, float, float],
    r: float,
    rgba: tuple[float, float, float, float] = _ORANGE,
) -> Shape:
    return Shape("cylinder", a, b, (r,), rgba)


def _box(
    c: tuple[float, float, float],
    half: tuple[float, float, float],
    rgba: tuple[float, float, float, float] = _ORANGE,
) -> Shape:
    return Shape("box", c, c, half, rgba)


#: Body names, root first: the base, the six moving links, the flange and the fixture.
BODY_NAMES: tuple[str, ...] = (
    "base",
    "link1",
    "link2",
    "link3",
    "link4",
    "link5",
    "link6",
    "flange",
    "fixture",
)

#: Shapes per body (frames as in the module docstring). The flange frame carries none.
BODY_SHAPES: dict[str, tuple[Shape, ...]] = {
    # base plate and the fixed foot of the turntable
    "base": (
        _box((0.0, 0.0, 0.055), (0.165, 0.165, 0.055), _DARK),
        _cyl((0.0, 0.0, 0.11), (0.0, 0.0, 0.16), 0.14, _DARK),
    ),
    # turntable, slanted column up to axis 2 at (0.18, 0, 0.40), axis-2 motor housing along +y
    "link1": (
        _cyl((0.0, 0.0, 0.16), (0.0, 0.0, 0.24), 0.15),
        _cap((0.04, 0.0, 0.24), (0.18, 0.0, 0.40), 0.10),
        _cyl((0.18, -0.14, 0.40), (0.18, 0.0, 0.40), 0.10),
    ),
    # upper arm: axis 2 at the origin, axis 3 at (0.60, 0, 0); beside the column along +z
    "link2": (
        _cyl((0.0, 0.0, 0.0), (0.0, 0.0, 0.17), 0.095),
        _cap((0.0, 0.0, 0.10), (0.60, 0.0, 0.10), 0.075),
        _cyl((0.60, 0.0, 0.03), (0.60, 0.0, 0.17), 0.08),
    ),
    # elbow: axis 3 at the origin, forearm root along +y towards the wrist at (0.12, 0.62, 0)
    "link3": (
        _cyl((0.0, 0.0, -0.09), (0.0, 0.0, 0.03), 0.085),
        _cap((0.0, 0.0, 0.0), (0.12, 0.0, 0.0), 0.08),
        _cap((0.12, 0.05, 0.0), (0.12, 0.25, 0.0), 0.075),
    ),
    # forearm: axis 4 is the body z axis, the wrist centre at (0, 0, -0.62)
    "link4": (_cap((0.0, 0.0, -0.27), (0.0, 0.0, -0.55), 0.06),),
    # wrist: axis 5 is the body z axis; the flange lies at (0, 0.115, 0)
    "link5": (
        _cyl((0.0, 0.0, -0.06), (0.0, 0.0, 0.06), 0.055),
        _cap((0.0, 0.0, 0.0), (0.0, 0.07, 0.0), 0.045),
    ),
    # flange disk: axis 6 is the body z axis, the flange face at z = -0.115
    "link6": (_cyl((0.0, 0.0, -0.08), (0.0, 0.0, -0.115), 0.04, _DARK),),
    "flange": (),
    # the fixture (flange frame): a bracket on the flange face and the 40 mm target block
    # centred 20 mm below the SMR (see models.kr5_arc.description.FIXTURE_TARGETS)
    "fixture": (
        _box((0.03, 0.02, 0.03), (0.045, 0.035, 0.03), _ALU),
        _box((0.06, 0.04, 0.08), (0.02, 0.02, 0.02), _ALU),
    ),
}

#: Mass of the measurement fixture with its targets (aluminium bracket and block), kg.
FIXTURE_MASS: float = 0.4
#: Radius of the spherically mounted retroreflector: a 0.5 inch (12.7 mm) SMR, metres.
SMR_RADIUS: float = 0.00635
#: Radius and thickness of a retro-reflective photogrammetry dot, metres.
PHOTO_TARGET_RADIUS: float = 0.003
PHOTO_TARGET_THICKNESS: float = 0.0004


def body_masses() -> dict[str, float]:
    """Mass of every body that carries shapes (kg): ``LINK_MASSES`` plus the fixture."""
    names = ("base", "link1", "link2", "link3", "link4", "link5", "link6")
    out = {n: float(m) for n, m in zip(names, LINK_MASSES, strict=True)}
    out["fixture"] = FIXTURE_MASS
    return out
