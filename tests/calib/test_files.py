"""calib.files: atomic writes keep the old file on failure and give the usual permissions."""

from __future__ import annotations

import errno
import os
import stat
from pathlib import Path

import pytest

from calib.errors import CalibError
from calib.io import files
from calib.io.files import FileWriteError, atomic_path, atomic_write_bytes, atomic_write_text


def _mode(path: Path) -> int:
    return stat.S_IMODE(path.stat().st_mode)


@pytest.mark.parametrize("mask", [0o022, 0o077, 0o002])
def test_permissions_follow_the_umask(tmp_path: Path, mask: int) -> None:
    old = os.umask(mask)
    try:
        path = atomic_write_text(tmp_path / "a.txt", "hello\n")
    finally:
        os.umask(old)
    assert path.read_text() == "hello\n"
    assert _mode(path) == 0o666 & ~mask


def test_bytes_are_written_unchanged(tmp_path: Path) -> None:
    data = bytes(range(256)) + b"\r\n\n"
    assert atomic_write_bytes(tmp_path / "b.bin", data).read_bytes() == data


def test_failure_inside_the_block_leaves_the_old_content(tmp_path: Path) -> None:
    path = atomic_write_text(tmp_path / "a.txt", "old")
    with pytest.raises(RuntimeError, match="writer broke"), atomic_path(path) as tmp:
        tmp.write_text("half")
        raise RuntimeError("writer broke")
    assert path.read_text() == "old"
    assert os.listdir(tmp_path) == ["a.txt"]


def test_enospc_gives_one_clear_error_naming_the_path(tmp_path: Path, monkeypatch) -> None:
    path = atomic_write_text(tmp_path / "results.json", "old")

    def full_disk(fd: int) -> None:
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(files.os, "fsync", full_disk)
    with pytest.raises(FileWriteError) as info:
        atomic_write_text(path, "new content")
    err = info.value
    assert isinstance(err, CalibError) and isinstance(err, OSError)
    assert str(path) in str(err) and "No space left on device" in str(err)
    assert err.errno == errno.ENOSPC and err.filename == str(path)
    assert path.read_text() == "old"
    assert os.listdir(tmp_path) == ["results.json"]


def test_failed_rename_leaves_old_content_and_no_temp(tmp_path: Path, monkeypatch) -> None:
    path = atomic_write_text(tmp_path / "a.txt", "old")

    def boom(src: str, dst: str) -> None:
        raise OSError("disk full")

    monkeypatch.setattr(files.os, "replace", boom)
    with pytest.raises(FileWriteError, match="disk full"):
        atomic_write_text(path, "new")
    assert path.read_text() == "old"
    assert os.listdir(tmp_path) == ["a.txt"]


def test_missing_folder_is_named(tmp_path: Path) -> None:
    target = tmp_path / "no-such-folder" / "a.txt"
    with pytest.raises(FileWriteError, match="no-such-folder"):
        atomic_write_text(target, "x")


def test_scenarios_io_re_exports_the_same_writers() -> None:
    from scenarios import io as sio

    assert sio.atomic_path is atomic_path
    assert sio.atomic_write_text is atomic_write_text
    assert sio.atomic_write_bytes is atomic_write_bytes
