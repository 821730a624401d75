"""The recording stream: open, close, its id, and the viewer sinks besides its file.

:func:`open_recording`, :func:`close_recording`, :func:`recording_id`, :class:`ViewerSinks`.

Part of the recording helpers (conventions in :mod:`scenarios.recording`, the public path of
every name here).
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

__all__ = ["ViewerSinks", "close_recording", "open_recording", "recording_id"]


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
