"""--spawn, --connect, --serve, --save: every result is written whether or not a viewer answers."""

from __future__ import annotations

import numpy as np
import pytest
import rerun as rr

from scenarios import recording as srec
from scenarios.recording import _stream


def _log_and_close(rec: rr.RecordingStream) -> None:
    rec.log("points", rr.Points3D(np.zeros((3, 3))), static=True)
    srec.close_recording(rec)


def test_connect_to_nobody_warns_once_and_writes_the_file(tmp_path, monkeypatch, capsys) -> None:
    monkeypatch.setattr(_stream, "VIEWER_WAIT_S", 0.3)
    path = tmp_path / "x.rrd"
    viewer = srec.ViewerSinks(connect=True, url="rerun+http://127.0.0.1:9/proxy")
    rec = srec.open_recording("test_app", 0, path, viewer=viewer)
    _log_and_close(rec)
    err = capsys.readouterr().err
    assert err.count("warning: --connect: no Rerun viewer answers at 127.0.0.1:9") == 1
    assert path.stat().st_size > 0


def test_spawn_names_its_recording_and_survives_a_missing_display(
    tmp_path, monkeypatch, capsys
) -> None:
    calls = []
    monkeypatch.setattr(rr, "spawn", lambda **kw: calls.append(kw))
    monkeypatch.setenv("DISPLAY", ":0")  # a display, but no viewer answers on the port
    monkeypatch.setattr(_stream, "VIEWER_WAIT_S", 0.3)
    monkeypatch.setattr(_stream, "DEFAULT_VIEWER_URL", "rerun+http://127.0.0.1:9/proxy")
    path = tmp_path / "y.rrd"
    rec = srec.open_recording("test_app", 0, path, viewer=srec.ViewerSinks(spawn=True))
    _log_and_close(rec)
    assert calls and calls[0]["recording"] is rec and calls[0]["connect"] is False
    assert "warning: --spawn" in capsys.readouterr().err
    assert path.stat().st_size > 0


def test_connect_to_a_listening_viewer_streams(tmp_path, monkeypatch) -> None:
    """A real gRPC server (Rerun's own) stands in for the viewer."""
    server = rr.RecordingStream("viewer_stand_in")
    url = server.serve_grpc(grpc_port=0) if _has_port_arg() else None
    if url is None:
        pytest.skip("this rerun-sdk cannot serve on a free port")
    path = tmp_path / "z.rrd"
    rec = srec.open_recording("test_app", 0, path, viewer=srec.ViewerSinks(connect=True, url=url))
    _log_and_close(rec)
    assert path.stat().st_size > 0
    server.disconnect()


def _has_port_arg() -> bool:
    import inspect

    return "grpc_port" in inspect.signature(rr.RecordingStream.serve_grpc).parameters
