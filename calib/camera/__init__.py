"""Cameras: the pinhole model with Brown-Conrady distortion, and triangulation of image points.

The one public import path of the package's names: :class:`PinholeCamera` and the distortion
(``_pinhole.py``), :func:`triangulate` (DLT and Gauss-Newton, ``_triangulation.py``).
"""

from calib.camera._pinhole import (
    PinholeCamera,
    distort_normalized,
    undistort_normalized,
    undistort_pixels,
)
from calib.camera._triangulation import Triangulation, triangulate

__all__ = [
    "PinholeCamera",
    "Triangulation",
    "distort_normalized",
    "triangulate",
    "undistort_normalized",
    "undistort_pixels",
]
