"""Atomic file writes: a file is either its old complete version or its new complete version.

Content goes to a temporary file next to the destination (same folder, so same file system),
is flushed and ``fsync``-ed, gets the usual permissions (``0o666 & ~umask``; ``mkstemp`` makes
``0o600``) and is then renamed onto the final name with :func:`os.replace`, which is atomic on
POSIX and Windows for paths on one file system. On any failure, including an interrupt, the
temporary file is removed and the old file stays as it was; an operating-system failure (a full
disk, a missing folder, no permission) is raised as one :class:`FileWriteError` that names the
path.

A run's files are written as a set with :func:`atomic_write_files`: every file is staged
(written, synced, permissions set) under a temporary name first, and only when all are staged
are they renamed onto their names, the last one (the set's index, e.g. ``results.json``) last.
A failure while staging (a full disk) changes none of the old files; the old index is removed
before the first rename, so an index never stands beside files of another run.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
import threading
from collections.abc import Iterator, Mapping
from pathlib import Path

from calib.errors import InvalidInputError
from calib.io.errors import FileWriteError

__all__ = [
    "FileWriteError",
    "atomic_path",
    "atomic_write_bytes",
    "atomic_write_files",
    "atomic_write_text",
]


def _write_error(
    final: Path, exc: OSError, state: str = "the previous file (if any) is unchanged"
) -> FileWriteError:
    reason = exc.strerror or str(exc) or type(exc).__name__
    err = FileWriteError(f"cannot write {str(final)!r}: {reason}; {state}")
    err.errno = exc.errno
    err.filename = str(final)
    return err


#: Where Linux states the process's umask without changing it (a ``Umask:`` line, kernel 4.7+).
_PROC_STATUS = "/proc/self/status"
_umask_lock = threading.Lock()
_umask_fallback: int | None = None


def _umask() -> int:
    """The process's umask, read without changing it where the system allows.

    ``os.umask`` can only read the mask by setting it: between the set and the restore every
    other thread creates files with the wrong permissions. So the mask comes from
    :data:`_PROC_STATUS` (current on every call); where that is missing, from one set and
    restore under a lock, remembered for the rest of the process.
    """
    global _umask_fallback
    try:
        with open(_PROC_STATUS, encoding="ascii", errors="replace") as status:
            for line in status:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8) & 0o777
    except (OSError, ValueError, IndexError):
        pass
    with _umask_lock:
        if _umask_fallback is None:
            mask = os.umask(0o022)
            os.umask(mask)
            _umask_fallback = mask
        return _umask_fallback


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; rename it onto ``path`` only on success.

    Use it for writers that want a file name::

        with atomic_path(out / "dataset.csv") as tmp:
            write_something(tmp)

    If the block raises (or the process is interrupted before the rename) the final file is
    untouched and the temporary file is removed.

    Args:
        path: the final file name.

    Yields:
        The temporary file's path (same folder, hidden name ending in ``.tmp``).

    Raises:
        FileWriteError: the temporary file cannot be created, written, synced or renamed (an
            ``OSError`` inside the block is converted too); the message names ``path``.
    """
    final = Path(path)
    try:
        fd, tmp_name = tempfile.mkstemp(prefix=f".{final.name}.", suffix=".tmp", dir=final.parent)
    except OSError as exc:
        raise _write_error(final, exc) from exc
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        yield tmp
        with open(tmp, "rb+") as handle:
            os.fsync(handle.fileno())
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, final)
    except BaseException as exc:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        if isinstance(exc, OSError) and not isinstance(exc, FileWriteError):
            raise _write_error(final, exc) from exc
        raise


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (module docstring).

    Returns:
        The final path.

    Raises:
        FileWriteError: the file cannot be written (the message names the path).
    """
    final = Path(path)
    with atomic_path(final) as tmp:
        tmp.write_bytes(data)
    return final


def atomic_write_text(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` as UTF-8 to ``path`` atomically (no newline translation).

    Returns:
        The final path.

    Raises:
        FileWriteError: the file cannot be written (the message names the path).
    """
    return atomic_write_bytes(path, text.encode("utf-8"))


def _stage(final: Path, data: bytes) -> Path:
    """``data`` in a synced temporary file next to ``final``, with the usual permissions."""
    fd, tmp_name = tempfile.mkstemp(prefix=f".{final.name}.", suffix=".tmp", dir=final.parent)
    tmp = Path(tmp_name)
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.chmod(tmp, 0o666 & ~_umask())
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        raise
    return tmp


def atomic_write_files(
    folder: str | os.PathLike[str], files: Mapping[str, str | bytes]
) -> list[Path]:
    """Write a set of files into ``folder``: all new, or (on a failure while staging) all old.

    Every file is staged first (module docstring); then the old copy of the last file of
    ``files``, the set's index, is removed, the others are renamed onto their names in order
    and the index last. Text is written as UTF-8 without newline translation.

    Args:
        folder: the existing folder the files go into.
        files: file name (no folder part) to content, in writing order; the last is the index.

    Returns:
        The final paths, in the order of ``files``.

    Raises:
        FileWriteError: a file cannot be staged (no old file was changed) or renamed (the set is
            incomplete and has no index); the message names the file and says which.
        InvalidInputError: a name with a folder part.
    """
    out = Path(folder)
    if not files:
        return []
    items = [
        (out / name, data.encode("utf-8") if isinstance(data, str) else bytes(data))
        for name, data in files.items()
    ]
    for final, _ in items:
        if final.parent != out or final.name in ("", ".", ".."):
            raise InvalidInputError(f"{final.name!r}: a file of a set is a plain file name")
    staged: list[tuple[Path, Path]] = []
    index = items[-1][0]
    try:
        for final, data in items:
            try:
                staged.append((_stage(final, data), final))
            except OSError as exc:
                raise _write_error(final, exc, "no file of the set was changed") from exc
        try:
            with contextlib.suppress(FileNotFoundError):
                index.unlink()
        except OSError as exc:
            raise _write_error(index, exc, "no file of the set was changed") from exc
        for tmp, final in staged:
            try:
                os.replace(tmp, final)
            except OSError as exc:
                state = (
                    f"the set in {str(out)!r} is incomplete: its index {index.name!r} was "
                    "removed and not written"
                )
                raise _write_error(final, exc, state) from exc
    except BaseException:
        for tmp, _ in staged:
            with contextlib.suppress(FileNotFoundError):
                tmp.unlink()
        raise
    return [final for final, _ in items]
