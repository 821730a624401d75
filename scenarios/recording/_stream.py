"""The recording stream: open, close, its id, and the viewer sinks besides its file.

:func:`open_recording`, :func:`close_recording`, :func:`recording_id`, :class:`ViewerSinks`.

Part of the recording helpers (conventions in :mod:`scenarios.recording`, the public path of
every name here).
"""

from __future__ import annotations

import os
import shutil
import socket
import sys
import time
import urllib.parse
from dataclasses import dataclass
from pathlib import Path

import rerun as rr
import rerun.blueprint as rrb

from calib.io.files import atomic_write_bytes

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
    """Open an explicit, deterministic recording stream whose file is ``path``.

    The stream is encoded in memory (a :class:`rerun.BinaryStream`) and
    :func:`close_recording` writes the file from Python. Rerun's own file sink is not used: when
    its writer hits a full disk, Rerun's ``set_sinks`` and ``flush`` block for ever (seen with
    rerun-sdk 0.41 and about 150 KB free); a file written here fails with an ``OSError`` we can
    report.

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
    memory = rec.binary_stream()
    memory.read(flush=False)  # the first sink's header: set_sinks replaces that sink
    sinks: list[rr.GrpcSink | rr.GrpcServerSink | rr.BinaryStream] = [memory]
    viewer = viewer or ViewerSinks()
    if viewer.spawn:
        if _spawn_viewer(rec):
            sinks.append(rr.GrpcSink())
    elif viewer.connect:
        url = viewer.url or DEFAULT_VIEWER_URL
        if _viewer_reachable(url, "--connect"):
            sinks.append(rr.GrpcSink(url))
    server = rr.GrpcServerSink() if viewer.serve else None
    if server is not None:
        sinks.append(server)
    rec.set_sinks(*sinks, default_blueprint=blueprint)
    if server is not None:
        rr.serve_web_viewer(open_browser=True, connect_to=server.uri)
    _OPEN[id(rec)] = _Open(rec, Path(path), memory, len(sinks) > 1)
    return rec


@dataclass(frozen=True)
class _Open:
    """An open stream's file, its in-memory sink, and whether a viewer sink is attached."""

    rec: rr.RecordingStream
    path: Path
    memory: rr.BinaryStream
    viewer: bool


#: The streams :func:`open_recording` opened and :func:`close_recording` has not closed.
_OPEN: dict[int, _Open] = {}


def _display_missing() -> bool:
    """Whether a viewer window has nowhere to open (Linux without X11 or Wayland)."""
    if not sys.platform.startswith("linux"):
        return False
    return not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def _viewer_executable() -> str | None:
    """The ``rerun`` viewer beside the running interpreter (a venv's ``bin``), else on ``PATH``.

    An IDE or cron runs ``venv/bin/python`` without the venv's ``bin`` on ``PATH``, where
    Rerun's own search finds nothing.
    """
    name = "rerun.exe" if sys.platform == "win32" else "rerun"
    beside = Path(sys.executable).parent / name
    if beside.is_file() and os.access(beside, os.X_OK):
        return str(beside)
    return shutil.which("rerun")


def _spawn_viewer(rec: rr.RecordingStream) -> bool:
    """Start a local viewer for ``rec``; whether it answers. Otherwise warn once, in our words."""
    if _display_missing():
        print(
            "warning: --spawn: no display (DISPLAY and WAYLAND_DISPLAY are unset), so no viewer "
            "is started; the recording is saved: copy the .rrd file to a machine with a "
            "display and open it with `rerun FILE.rrd`, or run with --serve and open the web "
            "viewer from a browser",
            file=sys.stderr,
        )
        return False
    executable = _viewer_executable()
    if executable is None:
        print(
            f"warning: --spawn: no Rerun viewer executable beside {sys.executable} or on PATH, "
            "so no viewer is started; the recording is saved: open it with `rerun FILE.rrd` "
            "(pip install rerun-sdk provides it)",
            file=sys.stderr,
        )
        return False
    try:
        # The spawned viewer must be told which recording to show: without ``recording`` Rerun
        # looks for a global one, finds none and ignores the call.
        rr.spawn(connect=False, recording=rec, executable_path=executable)
    except Exception as exc:  # rerun raises RuntimeError when the viewer does not start
        print(
            f"warning: --spawn: the Rerun viewer {executable} could not be started ({exc}); "
            "the recording is saved: open it with `rerun FILE.rrd`",
            file=sys.stderr,
        )
        return False
    return _viewer_reachable(DEFAULT_VIEWER_URL, "--spawn")


#: How long closing a recording waits for a viewer to take the data, s. A viewer that was never
#: reached (``--spawn`` without a display, ``--connect`` to nobody) or that was closed would
#: otherwise block the flush for ever.
FLUSH_TIMEOUT_S = 10.0


def close_recording(rec: rr.RecordingStream) -> bool:
    """Flush everything logged so far, disconnect, and write the ``.rrd`` file.

    A viewer sink that does not take the data within :data:`FLUSH_TIMEOUT_S` (or fails) costs
    one warning on standard error; the ``.rrd`` file is still written. A file that cannot be
    written (a full disk) costs one warning too, and no partial file is left: the run goes on
    with its other files.

    Returns:
        Whether the ``.rrd`` file was written.
    """
    state = _OPEN.pop(id(rec), None)
    try:
        rec.flush(timeout_sec=FLUSH_TIMEOUT_S)
    except Exception as exc:  # the gRPC sink of a viewer that went away
        print(
            f"warning: the Rerun viewer could not take the recording ({exc}); the .rrd file "
            "is written all the same: open it with `rerun FILE.rrd`",
            file=sys.stderr,
        )
    rec.disconnect()
    if state is None:  # a stream not opened by open_recording: its sinks are its own
        return True
    data = state.memory.read(flush=False) or b""
    try:
        atomic_write_bytes(state.path, data)
    except OSError as exc:  # calib.io.files.FileWriteError: no partial file is left
        reason = os.strerror(exc.errno) if exc.errno else str(exc)
        print(
            f"warning: the recording {state.path} could not be written ({reason}); the run "
            "goes on without it",
            file=sys.stderr,
        )
        return False
    return True
