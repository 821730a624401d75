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

This module holds the stream (:func:`open_recording`, :func:`close_recording`,
:func:`recording_id`, :class:`ViewerSinks`); what goes in it lives in
:mod:`scenarios.recording_cell` (the cell: frames, robot shapes and poses, cameras, images,
:data:`PALETTE`) and :mod:`scenarios.recording_data` (points, residual arrows coloured by size,
markdown, series styles, blueprint views). Every name of both is re-exported here, so
``from scenarios.recording import log_points`` keeps working.
"""

from __future__ import annotations

import os
import socket
import sys
import time
import urllib.parse
from dataclasses import dataclass
from pathlib import Path

import rerun as rr
import rerun.blueprint as rrb

from scenarios.recording_cell import (
    JPEG_QUALITY,
    PALETTE,
    log_body_poses,
    log_camera_image,
    log_frame,
    log_pinhole,
    log_robot_shapes,
    wxyz_to_xyzw,
)
from scenarios.recording_data import (
    cell_view,
    hidden_entities,
    log_arrows,
    log_markdown,
    log_points,
    log_series_style,
    magnitude_colors,
)

__all__ = [
    "JPEG_QUALITY",
    "PALETTE",
    "ViewerSinks",
    "cell_view",
    "close_recording",
    "hidden_entities",
    "log_arrows",
    "log_body_poses",
    "log_camera_image",
    "log_frame",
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


@dataclass(frozen=True)
class ViewerSinks:
    """Where a recording goes besides its file (parsed from Rerun's own command-line flags).

    Attributes:
        spawn: start a local viewer and stream to it.
        connect: stream to a running viewer at ``url`` (Rerun's default URL when ``None``).
        url: gRPC URL for ``connect``.
        serve: host a gRPC server and a web viewer (the process then waits for Ctrl-C).
    """

    spawn: bool = False
    connect: bool = False
    url: str | None = None
    serve: bool = False


#: Where a local viewer listens (``rerun`` and ``rr.spawn`` default).
DEFAULT_VIEWER_URL = "rerun+http://127.0.0.1:9876/proxy"
#: How long to wait for a viewer's port to accept a connection, s.
VIEWER_WAIT_S = 5.0


def _viewer_reachable(url: str, flag: str) -> bool:
    """Whether a viewer accepts connections at ``url``; if not, say so once on standard error.

    A run whose viewer cannot be reached (no display for ``--spawn``, nobody listening for
    ``--connect``) still writes every result and the ``.rrd`` file.
    """
    parsed = urllib.parse.urlparse(url.replace("rerun+", "", 1))
    host, port = parsed.hostname or "127.0.0.1", parsed.port or 9876
    deadline = time.monotonic() + VIEWER_WAIT_S
    while True:
        try:
            with socket.create_connection((host, port), timeout=0.5):
                return True
        except OSError:
            if time.monotonic() >= deadline:
                break
            time.sleep(0.2)
    print(
        f"warning: {flag}: no Rerun viewer answers at {host}:{port} (no display, or none "
        "running); the run goes on and writes the .rrd file: open it later with `rerun FILE.rrd`",
        file=sys.stderr,
    )
    return False


def recording_id(app_id: str, seed: int) -> str:
    """Deterministic recording id for ``app_id`` run with ``seed``."""
    return f"{app_id}-seed-{int(seed)}"


def open_recording(
    app_id: str,
    seed: int,
    path: str | os.PathLike[str],
    *,
    blueprint: rrb.BlueprintLike | None = None,
    viewer: ViewerSinks | None = None,
) -> rr.RecordingStream:
    """Open an explicit, deterministic recording stream writing to ``path``.

    Args:
        app_id: Rerun application id (the scenario's name).
        seed: the run's seed; it makes the recording id.
        path: the ``.rrd`` file to write (its folder must exist).
        blueprint: default blueprint stored with the recording.
        viewer: extra sinks (spawned or connected viewer, web server).

    Returns:
        The stream; log with ``rec.log(...)`` and finish with :func:`close_recording`.
    """
    rec = rr.RecordingStream(app_id, recording_id=recording_id(app_id, seed), send_properties=False)
    rec.set_log_time_enabled(False)
    rec.set_log_tick_enabled(False)
    sinks: list[rr.FileSink | rr.GrpcSink] = [rr.FileSink(str(Path(path)))]
    viewer = viewer or ViewerSinks()
    if viewer.spawn:
        # The spawned viewer must be told which recording to show: without ``recording`` Rerun
        # looks for a global one, finds none and ignores the call.
        rr.spawn(connect=False, recording=rec)
        if _viewer_reachable(DEFAULT_VIEWER_URL, "--spawn"):
            sinks.append(rr.GrpcSink())
    elif viewer.connect:
        url = viewer.url or DEFAULT_VIEWER_URL
        if _viewer_reachable(url, "--connect"):
            sinks.append(rr.GrpcSink(url))
    rec.set_sinks(*sinks, default_blueprint=blueprint)
    if viewer.serve:
        url = rec.serve_grpc(default_blueprint=blueprint)
        rr.serve_web_viewer(open_browser=True, connect_to=url)
    return rec


#: How long closing a recording waits for a viewer to take the data, s. A viewer that was never
#: reached (``--spawn`` without a display, ``--connect`` to nobody) or that was closed would
#: otherwise block the flush for ever.
FLUSH_TIMEOUT_S = 10.0


def close_recording(rec: rr.RecordingStream) -> None:
    """Flush everything logged so far and disconnect (writes the ``.rrd`` footer).

    A viewer sink that does not take the data within :data:`FLUSH_TIMEOUT_S` (or fails) costs
    one warning on standard error; the ``.rrd`` file is still completed.
    """
    try:
        rec.flush(timeout_sec=FLUSH_TIMEOUT_S)
    except Exception as exc:  # the gRPC sink of a viewer that went away
        print(
            f"warning: the Rerun viewer could not take the recording ({exc}); the .rrd file "
            "is written all the same: open it with `rerun FILE.rrd`",
            file=sys.stderr,
        )
    rec.disconnect()
