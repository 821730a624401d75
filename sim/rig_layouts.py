"""Where the camera rig stands: its layouts, its default station and the volume it must see.

Plain data and one pose (numpy only, no MuJoCo), so that the command lines can list the layouts
before they import anything heavy.

The rig frame ``camera_rig`` has its origin at the aim point and ``z`` up;
:func:`default_rig_pose` puts it at the paper's cube with its x axis pointing back at the robot,
so rig azimuth 0 looks from the robot's side, 90 deg from the robot's right (world ``-y``) and
180 deg from the front (world ``+x``, where the laser tracker stands).

A layout is the cameras' azimuths and elevations in the rig frame **together with** the rule
the cube plan orients the tool by (:data:`TOOL_FACING`), because the two decide together what
each sensor sees: the SMR faces along the flange z axis and must stay inside the tracker's
acceptance cone (+-30 deg), while the photogrammetry targets face sideways (flange +-x, +-y)
and must stay inside the cameras' incidence limit (70 deg).

Layouts (:data:`RIG_LAYOUTS`):

``paper`` (the default). The paper says only that the four 6 mm cameras are "symmetrically
formed" and cover the robot's working range (Liu et al. 2016, section 4.1); where they stand is
assumed here. All four stand on the robot's right front, at azimuths 80, 100, 120 and 140 deg
(world ``-100`` to ``-40`` deg from the robot's forward axis), symmetric about their middle
(azimuth 110, 76 deg from the tracker's beam), the outer two low (20 deg) and the inner two high
(35 deg), 2.5 m from the aim point. The tool faces the tracker (``"tracker"``): the SMR looks
down the beam (within 5 deg over the cube) and the ring of photogrammetry targets is rolled
about the flange axis until one of them (``photo_2``) faces the rig, so all four cameras see it
at every cube pose (incidence below 50 deg). Cameras further behind the flange (azimuths below
80 deg) lose ``photo_2`` behind the fixture body; the other three targets face away from the
rig (four cameras cannot see four targets facing four ways three times each).

``paper_2016_v1``: the first layout of this testbench, four cameras in front of the robot at
azimuths 105, 150, 210, 255 deg, the tool facing the mean of the directions to the tracker and
to the rig (``"sensors"``). Its cameras 2 and 3 never see ``photo_2``, the target the rig then
measures best, so its "four-camera" registration uses two cameras. Kept so that figures recorded
on it can be reproduced (:meth:`sim.cell.CellConfig.legacy`).

``surround``: twelve cameras (a common motion-capture count) in three groups: three on each
side of the cube (azimuths 70-130 and 230-290 deg, for the side-facing targets), three high
(elevations 55-60 deg, for the upward-facing one) and three low (-15 to -18 deg, 0.15 m above
the floor at 2.5 m, for the downward-facing one), so that every fixture target is seen by at
least three cameras at most cube poses; the tool faces the mean of the sensors (``"sensors"``).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from calib import transforms as tf

__all__ = [
    "DEFAULT_LAYOUT",
    "DEFAULT_WORKING_VOLUME",
    "LEGACY_LAYOUT",
    "RIG_LAYOUTS",
    "TOOL_FACING",
    "RigLayout",
    "default_rig_pose",
]

Array = NDArray[np.float64]

#: How the cube plan orients the tool (:func:`scenarios.pipeline.cube_plan.tool_orientation`).
#: ``"sensors"``: the flange z axis (the SMR) points along the mean of the unit vectors from the
#: cube to the tracker head and to the rig's mean camera centre, the flange x axis horizontal.
#: ``"tracker"``: the flange z axis points at the tracker head and the tool is rolled about it
#: so that the photogrammetry target nearest in roll faces the rig's mean camera centre.
TOOL_FACING: tuple[str, ...] = ("sensors", "tracker")


class RigLayout(NamedTuple):
    """One camera layout (indexable as ``(azimuths_deg, elevations_deg, ...)``).

    Attributes:
        azimuths_deg: camera azimuths about the rig z axis from its x axis, deg.
        elevations_deg: camera elevations above the rig's xy plane, deg.
        tool_facing: the tool-orientation rule of the cube plan (:data:`TOOL_FACING`).
        description: one line for users (``--rig-layout`` help, reports).
    """

    azimuths_deg: tuple[float, ...]
    elevations_deg: tuple[float, ...]
    tool_facing: str
    description: str


#: Camera layouts by name (module docstring). The first is the default.
RIG_LAYOUTS: dict[str, RigLayout] = {
    "paper": RigLayout(
        (80.0, 100.0, 120.0, 140.0),
        (20.0, 35.0, 35.0, 20.0),
        "tracker",
        "four cameras at the robot's right front, the tool facing the tracker (default)",
    ),
    "paper_2016_v1": RigLayout(
        (105.0, 150.0, 210.0, 255.0),
        (15.0, 35.0, 35.0, 15.0),
        "sensors",
        "the first four-camera layout, in front of the robot (two cameras see photo_2)",
    ),
    "surround": RigLayout(
        (70.0, 100.0, 130.0, 150.0, 180.0, 210.0, 230.0, 260.0, 290.0, 160.0, 200.0, 180.0),
        (10.0, 30.0, 10.0, 55.0, 60.0, 55.0, 10.0, 30.0, 10.0, -18.0, -18.0, -15.0),
        "sensors",
        "twelve cameras around the cell, every fixture target seen three times",
    ),
}

#: The layout of the default cell.
DEFAULT_LAYOUT = "paper"
#: The layout of :meth:`sim.cell.CellConfig.legacy` (the figures recorded before this layout).
LEGACY_LAYOUT = "paper_2016_v1"

#: World-frame box ``[[xmin, ymin, zmin], [xmax, ymax, zmax]]`` (m) the rig must see, for the
#: robot base at the world origin: the paper's cube (base 900..1100, 0..200, 800..1000 mm)
#: and the calibration region around (750, 0, 1000) mm.
DEFAULT_WORKING_VOLUME: Array = np.array([[0.6, -0.15, 0.75], [1.15, 0.25, 1.1]])


def default_rig_pose() -> Array:
    """``T_world_rig``: aim point at world (0.9, 0.05, 0.93) m, x axis turned 180 deg.

    The aim point sits between the paper's cube centre (1.0, 0.1, 0.9) m and the calibration
    region centre (0.75, 0, 1.0) m (robot base at the world origin); the cameras stand 2.5 m
    from it at the azimuths of their layout.
    """
    return tf.homogeneous(tf.rot_z(np.pi), [0.9, 0.05, 0.93])
