"""Rerun 0.41 helpers shared by the scenarios: one explicit recording stream and what goes in it.

Conventions (every scenario follows them, so recordings look alike):

* One explicit :class:`rerun.RecordingStream` per run (:func:`open_recording`), never Rerun's
  global state. Deterministic settings: ``send_properties=False``, log time and log tick off,
  and a recording id made from the application id and the seed (``"cube_registration-seed-7"``),
  so two runs of one seed land in the same recording in the viewer. (Rerun still stamps row
  ids, so the ``.rrd`` bytes differ between runs; the results JSON is the byte-stable output.)
* The recording always goes to a file (``--save`` or the default in the output folder) and,
  on request, also to a viewer (``--spawn``, ``--connect [--url]``, ``--serve``).
* The 3D scene lives under ``world/``, in metres, in the ``world`` frame, right-handed z up
  (``rr.ViewCoordinates.RIGHT_HAND_Z_UP``). Robot links are ``world/robot/<body>``: their
  shapes are logged once (static) in the body frame from the MuJoCo model's geoms, their poses
  on the ``pose`` timeline (:func:`log_robot_shapes`, :func:`log_body_poses`).
* Positions are stored by Rerun as float32 (about 0.1 um at 2 m): for viewing, not for truth.
* :func:`close_recording` flushes and disconnects, which writes the file's footer: call it (in a
  ``finally``) before the process reads the file or ends.

This package is the one public path of every name (``from scenarios.recording import
log_points``); its private modules hold the parts: ``_stream`` the stream
(:func:`open_recording`, :func:`close_recording`, :func:`recording_id`, :class:`ViewerSinks`),
``_cell`` the cell (frames, robot shapes and poses, cameras, images, :data:`PALETTE`) and
``_data`` the data and the views (points, residual arrows coloured by size and their colour
key, scene labels, markdown, series styles, blueprint views).

Importing it imports rerun and mujoco: a command imports it after parsing its arguments, so
``--help`` stays fast.
"""

from scenarios.recording._cell import (
    JPEG_QUALITY,
    PALETTE,
    log_body_poses,
    log_camera_image,
    log_frame,
    log_pinhole,
    log_robot_shapes,
    wxyz_to_xyzw,
)
from scenarios.recording._data import (
    LABEL_COLOR,
    cell_view,
    color_key,
    hidden_entities,
    log_arrows,
    log_label,
    log_markdown,
    log_points,
    log_series_style,
    magnitude_colors,
)
from scenarios.recording._stream import (
    ViewerSinks,
    close_recording,
    open_recording,
    recording_id,
)

__all__ = [
    "JPEG_QUALITY",
    "LABEL_COLOR",
    "PALETTE",
    "ViewerSinks",
    "cell_view",
    "close_recording",
    "color_key",
    "hidden_entities",
    "log_arrows",
    "log_body_poses",
    "log_camera_image",
    "log_frame",
    "log_label",
    "log_markdown",
    "log_pinhole",
    "log_points",
    "log_robot_shapes",
    "log_series_style",
    "magnitude_colors",
    "open_recording",
    "recording_id",
    "wxyz_to_xyzw",
]
