"""No hang, no half-done file: a full disk, a signal, a huge request, a missing viewer, a bad flag.

Each test runs what a user ran (a command in a bounded subprocess where the failure was a hang)
and asserts the one property that was broken.
"""

from __future__ import annotations

import errno
import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import rerun as rr

from calib.io.files import FileWriteError
from scenarios import recording as srec
from scenarios.recording import _stream

ROOT = Path(__file__).resolve().parents[2]


def _env(**changes: str | None) -> dict[str, str]:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    for key, value in changes.items():
        if value is None:
            env.pop(key, None)
        else:
            env[key] = value
    return env


def _command(args: list[str], timeout: float, **env: str | None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, *args],
        cwd=ROOT,
        env=_env(**env),
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
    )


@pytest.fixture
def small_disk(tmp_path):
    """A 200 KB tmpfs (root only) with about 150 KB free, unmounted afterwards."""
    if os.geteuid() != 0 or not sys.platform.startswith("linux"):
        pytest.skip("mounting a small tmpfs needs root on Linux")
    mount = tmp_path / "small_disk"
    mount.mkdir()
    done = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", "size=200k", "tmpfs", str(mount)],
        capture_output=True,
        check=False,
        timeout=10,
    )
    if done.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {done.stderr.decode().strip()}")
    try:
        (mount / "fill").write_bytes(b"\0" * 50 * 1024)
        yield mount
    finally:
        subprocess.run(["umount", "-l", str(mount)], check=False, timeout=10)


# --- 1. a recording on a full disk ------------------------------------------------------------


def test_recording_on_a_full_disk_warns_and_the_run_keeps_its_other_files(small_disk) -> None:
    """Rerun's file sink blocked for ever in set_sinks here; now: one warning, no .rrd."""
    out = small_disk / "out"
    done = _command(["-m", "scenarios.cube_registration", "--out", str(out), "--quiet"], 120)
    assert done.returncode == 0, done.stderr
    assert done.stderr.count("warning: the recording") == 1
    assert "No space left on device" in done.stderr
    names = sorted(p.name for p in out.iterdir())
    assert names == ["dataset_camera_rig.csv", "dataset_tracker.csv", "report.md", "results.json"]
    assert "recording" not in json.loads((out / "results.json").read_text())["files"]


def test_an_unwritable_recording_costs_one_warning_and_no_partial_file(
    tmp_path, monkeypatch, capsys
) -> None:
    def no_space(path, data):
        raise FileWriteError(f"cannot write {str(path)!r}: No space left on device")

    monkeypatch.setattr(_stream, "atomic_write_bytes", no_space)
    path = tmp_path / "x.rrd"
    rec = srec.open_recording("test_app", 0, path)
    rec.log("points", rr.Points3D(np.zeros((3, 3))), static=True)
    assert srec.close_recording(rec) is False
    assert capsys.readouterr().err.count("warning: the recording") == 1
    assert list(tmp_path.iterdir()) == []


def test_a_missing_recording_is_left_out_of_the_run_files(run_small, tmp_path, monkeypatch) -> None:
    """The scenario goes on: results.json lists the files there are, none that is missing."""

    def no_space(path, data):
        err = FileWriteError(f"cannot write {str(path)!r}: No space left on device")
        err.errno = errno.ENOSPC
        raise err

    monkeypatch.setattr(_stream, "atomic_write_bytes", no_space)
    result = run_small(tmp_path)
    assert "recording" not in result.files and "recording" not in result.results["files"]
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "dataset_camera_rig.csv",
        "dataset_tracker.csv",
        "report.md",
        "results.json",
    ]


def test_a_recording_written_from_memory_reads_back_whole(tmp_path) -> None:
    path = tmp_path / "x.rrd"
    rec = srec.open_recording("test_app", 0, path)
    rec.log("points", rr.Points3D(np.arange(30.0).reshape(10, 3)), static=True)
    assert srec.close_recording(rec) is True
    import rerun_bindings

    assert rerun_bindings.check_for_rrd_footer(str(path))


def test_a_study_whose_recording_cannot_be_written_lists_no_recording(
    tmp_path, monkeypatch, capsys
) -> None:
    from scenarios.monte_carlo.recording import write_recording

    def no_space(path, data):
        raise FileWriteError(f"cannot write {str(path)!r}: No space left on device")

    monkeypatch.setattr(_stream, "atomic_write_bytes", no_space)
    path = tmp_path / "monte_carlo_x.rrd"
    got = write_recording(path, app_id="monte_carlo_x", seed=0, panels=[], summary_markdown="x")
    assert got is None and not path.exists()
    assert capsys.readouterr().err.count("warning: the recording") == 1


# --- 2. SIGTERM, SIGKILL and Ctrl-C during a scenario -----------------------------------------


def _start_and_wait_for_staging(out: Path) -> subprocess.Popen:
    """Start the cube scenario writing to ``out``; return once its staging folder exists."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "scenarios.cube_registration", "--out", str(out), "--quiet"],
        cwd=ROOT,
        env=_env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 60
    while not any(out.glob(".cube_registration.partial-*")):
        if proc.poll() is not None or time.monotonic() > deadline:
            proc.kill()
            pytest.fail(f"the run made no staging folder: {proc.communicate(timeout=10)}")
        time.sleep(0.05)
    return proc


@pytest.mark.parametrize(
    ("signum", "status", "said"),
    [(signal.SIGTERM, 143, "terminated (SIGTERM)"), (signal.SIGINT, 130, "interrupted (Ctrl-C)")],
)
def test_a_signal_during_a_scenario_is_one_line_and_leaves_no_staging_folder(
    tmp_path, signum, status, said
) -> None:
    out = tmp_path / "out"
    out.mkdir()
    (out / "results.json").write_text("previous\n")
    proc = _start_and_wait_for_staging(out)
    proc.send_signal(signum)
    try:
        _, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == status, err
    assert err == f"aborted: {said}; the previous results in {out} are kept\n"
    assert sorted(p.name for p in out.iterdir()) == ["results.json"]
    assert (out / "results.json").read_text() == "previous\n"


def test_the_next_run_removes_the_staging_folder_of_a_killed_run(run_small, tmp_path) -> None:
    out = tmp_path / "out"
    out.mkdir()
    proc = _start_and_wait_for_staging(out)
    proc.kill()  # SIGKILL: no clean-up can run
    proc.communicate(timeout=30)
    killed = list(out.glob(".cube_registration.partial-*"))
    assert len(killed) == 1 and str(proc.pid) in killed[0].name
    alive = out / f".cube_registration.partial-{os.getppid()}-running"
    alive.mkdir()  # a run in progress (its process is alive) keeps its folder
    run_small(out)
    assert sorted(p.name for p in out.iterdir() if p.name.startswith(".")) == [alive.name]


# --- 3. a huge --trials -----------------------------------------------------------------------


def _limit_memory() -> None:  # the command before the bound built a 1e9-element list
    import resource

    resource.setrlimit(resource.RLIMIT_AS, (4 << 30, 4 << 30))


def test_a_huge_trial_count_is_refused_at_once_with_the_bound(tmp_path) -> None:
    out = tmp_path / "out"
    done = subprocess.run(
        [sys.executable, "-m", "scenarios.monte_carlo", "--study", "registration"]
        + ["--trials", "1000000000", "--out", str(out), "--no-progress"],
        cwd=ROOT,
        env=_env(),
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
        preexec_fn=_limit_memory,
    )
    assert done.returncode == 2, done.stderr
    assert done.stderr.startswith("error: --trials 1,000,000,000 is more than a study may hold")
    assert "1,000,000" in done.stderr and done.stderr.count("\n") == 1
    assert not out.exists()


def test_finished_trials_are_found_by_listing_the_folder(tmp_path) -> None:
    """Five million trials asked for, three on disk: three files read, no five million probes."""
    from scenarios.monte_carlo import runner

    folder = tmp_path / runner.TRIAL_DIR
    folder.mkdir()
    for k in (0, 7, 4_999_999):
        (folder / f"trial_{k:06d}.json").write_text(
            json.dumps({"trial": k, "config_id": "c", "result": {}})
        )
    (folder / "trial_5000000.json").write_text("{}")  # beyond the trials asked for
    (folder / "trial_notes.json").write_text("{}")  # not a trial file
    t0 = time.perf_counter()
    found = runner.load_trials(tmp_path, 5_000_000, "c")
    assert sorted(found) == [0, 7, 4_999_999]
    assert time.perf_counter() - t0 < 2.0


# --- 4. --spawn without an activated environment, without a display -------------------------


def _path_without_the_venv() -> str:
    venv_bin = str(Path(sys.executable).parent)
    return os.pathsep.join(p for p in os.environ.get("PATH", "").split(os.pathsep) if p != venv_bin)


def test_spawn_without_a_display_warns_once_and_writes_every_file(tmp_path) -> None:
    """venv/bin/python run from cron: no venv on PATH, no display; rr.spawn used to crash."""
    out = tmp_path / "out"
    done = _command(
        ["-m", "scenarios.cube_registration", "--out", str(out), "--quiet", "--spawn"]
        + ["--cube-grid", "2", "2", "2", "--repeats", "2"],
        120,
        PATH=_path_without_the_venv(),
        DISPLAY=None,
        WAYLAND_DISPLAY=None,
    )
    assert done.returncode == 0, done.stderr
    assert done.stderr.count("warning: --spawn: no display") == 1
    assert "Traceback" not in done.stderr
    assert {"results.json", "report.md", "cube_registration.rrd"} <= {p.name for p in out.iterdir()}


def _spawned(monkeypatch) -> list[dict]:
    calls: list[dict] = []
    monkeypatch.setattr(rr, "spawn", lambda **kw: calls.append(kw))
    monkeypatch.setattr(_stream, "VIEWER_WAIT_S", 0.2)
    monkeypatch.setattr(_stream, "DEFAULT_VIEWER_URL", "rerun+http://127.0.0.1:9/proxy")
    monkeypatch.setenv("DISPLAY", ":0")
    return calls


def test_spawn_finds_the_viewer_beside_the_interpreter(tmp_path, monkeypatch) -> None:
    calls = _spawned(monkeypatch)
    venv_bin = tmp_path / "venv" / "bin"
    venv_bin.mkdir(parents=True)
    viewer = venv_bin / "rerun"
    viewer.write_text("#!/bin/sh\n")
    viewer.chmod(0o755)
    monkeypatch.setattr(sys, "executable", str(venv_bin / "python"))
    monkeypatch.setenv("PATH", str(tmp_path / "empty"))
    path = tmp_path / "x.rrd"
    rec = srec.open_recording("test_app", 0, path, viewer=srec.ViewerSinks(spawn=True))
    srec.close_recording(rec)
    assert [c["executable_path"] for c in calls] == [str(viewer)]


def test_spawn_without_a_viewer_warns_once_in_our_words(tmp_path, monkeypatch, capsys) -> None:
    calls = _spawned(monkeypatch)
    monkeypatch.setattr(sys, "executable", str(tmp_path / "python"))
    monkeypatch.setenv("PATH", str(tmp_path / "empty"))
    path = tmp_path / "x.rrd"
    rec = srec.open_recording("test_app", 0, path, viewer=srec.ViewerSinks(spawn=True))
    assert srec.close_recording(rec) is True
    err = capsys.readouterr().err
    assert calls == [] and err.count("warning: --spawn: no Rerun viewer executable") == 1
    assert err.count("\n") == 1 and path.stat().st_size > 0


def test_a_viewer_that_does_not_start_costs_one_warning(tmp_path, monkeypatch, capsys) -> None:
    _spawned(monkeypatch)

    def fails(**kw):
        raise RuntimeError("Failed to find Rerun Viewer executable in PATH")

    monkeypatch.setattr(rr, "spawn", fails)
    path = tmp_path / "x.rrd"
    rec = srec.open_recording("test_app", 0, path, viewer=srec.ViewerSinks(spawn=True))
    assert srec.close_recording(rec) is True
    err = capsys.readouterr().err
    assert err.count("could not be started (Failed to find Rerun Viewer") == 1
    assert err.count("\n") == 1 and path.stat().st_size > 0


# --- 5. refusals: one line naming what is wrong, quickly, and no --out ------------------------


def _monte_carlo(out: Path, *args: str, timeout: float = 60) -> subprocess.CompletedProcess:
    return _command(
        ["-m", "scenarios.monte_carlo", "--study", "registration", "--trials", "2"]
        + ["--out", str(out), "--no-progress", *args],
        timeout,
    )


def test_a_bad_set_value_names_the_key_and_the_type(tmp_path) -> None:
    out = tmp_path / "out"
    done = _monte_carlo(out, "--set", "station_shift_mm=abc")
    assert done.returncode == 2
    assert done.stderr == (
        "error: option station_shift_mm must be a number (default 150.0), got 'abc'\n"
    )
    assert not out.exists()


@pytest.mark.parametrize(
    ("address", "said"),
    [
        ("not a url", "is not a scheduler address: expected tcp://HOST:PORT"),
        ("tcp://127.0.0.1:9", "nothing answers at 127.0.0.1:9"),
    ],
)
def test_a_scheduler_that_is_not_there_is_one_line_at_once(tmp_path, address, said) -> None:
    out = tmp_path / "out"
    t0 = time.monotonic()
    done = _monte_carlo(out, "--scheduler", address)
    assert time.monotonic() - t0 < 15
    assert done.returncode == 2, done.stderr
    assert done.stderr.startswith(f"error: --scheduler {address!r}") and said in done.stderr
    assert done.stderr.count("\n") == 1
    assert not out.exists()


def test_a_service_that_is_not_a_dask_scheduler_is_one_line_quickly(tmp_path) -> None:
    """A local TCP service that speaks something else: distributed read its bytes as a frame
    length (3 EiB), and the failed client's __del__ waited 20 s and printed a traceback."""
    pytest.importorskip("distributed")
    server = socket.create_server(("127.0.0.1", 0))
    port = server.getsockname()[1]
    stop = threading.Event()

    def answer() -> None:
        server.settimeout(0.2)
        while not stop.is_set():
            try:
                conn, _ = server.accept()
            except OSError:
                continue
            with conn:
                conn.sendall(b"HTTP/1.0 200 OK\r\n\r\nnot a Dask scheduler\n" * 4)
                stop.wait(5)

    thread = threading.Thread(target=answer, daemon=True)
    thread.start()
    out = tmp_path / "out"
    try:
        t0 = time.monotonic()
        done = _monte_carlo(out, "--scheduler", f"tcp://127.0.0.1:{port}")
        took = time.monotonic() - t0
    finally:
        stop.set()
        thread.join(timeout=5)
        server.close()
    assert done.returncode == 2, done.stderr
    assert done.stderr.startswith(f"error: --scheduler 'tcp://127.0.0.1:{port}': no Dask")
    assert done.stderr.count("\n") == 1, done.stderr
    assert took < 15
    assert not out.exists()


def test_a_refused_scenario_leaves_no_output_folder(tmp_path, capsys) -> None:
    """--json into a folder that cannot be made: refused after --out was checked (made)."""
    from scenarios.cube.__main__ import main

    out = tmp_path / "new" / "out"
    status = main(["--out", str(out), "--json", "/proc/no/such/results.json", "--quiet"])
    assert status == 2
    assert capsys.readouterr().err.startswith("error: --json")
    assert not (tmp_path / "new").exists()


# --- 6. the quick and the full crossover study ----------------------------------------------


@pytest.mark.parametrize(
    ("flags", "folder"),
    [
        ([], "crossover"),
        (["--quick"], "crossover_quick"),
        (["--set", "quick=true"], "crossover_quick"),
    ],
)
def test_the_quick_crossover_study_has_its_own_default_folder(
    tmp_path, monkeypatch, capsys, flags, folder
) -> None:
    """A folder holds one configuration's trials: sharing one refused the full study."""
    from scenarios.monte_carlo import __main__ as mc_main

    seen: list[Path] = []

    def stop(study, trials, *, out_dir, **kwargs):
        seen.append(Path(out_dir))
        raise ValueError("stopped by the test")

    monkeypatch.setattr(mc_main, "run_study", stop)
    monkeypatch.chdir(tmp_path)
    assert mc_main.main(["--study", "crossover", "--no-progress", *flags]) == 2
    assert seen == [Path("out") / "monte_carlo" / folder]
    assert "stopped by the test" in capsys.readouterr().err
