"""Atomic file writes: a file is either its old complete version or its new complete version.

Content goes to a temporary file next to the destination (same folder, so same file system),
is flushed and ``fsync``-ed, gets the usual permissions (``0o666 & ~umask``; ``mkstemp`` makes
``0o600``) and is then renamed onto the final name with :func:`os.replace`, which is atomic on
POSIX and Windows for paths on one file system. On any failure, including an interrupt, the
temporary file is removed and the old file stays as it was; an operating-system failure (a full
disk, a missing folder, no permission) is raised as one :class:`FileWriteError` that names the
path.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

from calib.io.errors import FileWriteError

__all__ = ["FileWriteError", "atomic_path", "atomic_write_bytes", "atomic_write_text"]


def _write_error(final: Path, exc: OSError) -> FileWriteError:
    reason = exc.strerror or str(exc) or type(exc).__name__
    err = FileWriteError(
        f"cannot write {str(final)!r}: {reason}; the previous file (if any) is unchanged"
    )
    err.errno = exc.errno
    err.filename = str(final)
    return err


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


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
