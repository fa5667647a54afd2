"""Files on disk: atomic writes (temporary file, fsync, rename) and the checks before a read."""

from __future__ import annotations

import os
import stat
import uuid
from collections.abc import Callable
from pathlib import Path

from aerotether.errors import ModelError

__all__ = ["atomic_write", "fsync_dir", "readable_file"]


def atomic_write(path, write: Callable[[Path], None]) -> None:
    """``write(tmp)`` to a temporary file beside ``path``, flushed to disk
    (fsync), then renamed over ``path`` (``os.replace``, atomic on POSIX and
    Windows) and the folder's entry flushed too. A kill, a full disk or an
    exception at any point leaves the old file whole (or none) and no
    temporary file from a write that raised. An unwritable folder is a
    ModelError naming the path."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}-{uuid.uuid4().hex[:8]}")
    try:
        write(tmp)
        with open(tmp, "rb") as f:
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException as exc:
        try:
            tmp.unlink(missing_ok=True)
        except OSError:
            pass
        if isinstance(exc, (PermissionError, IsADirectoryError)) or (
                isinstance(exc, OSError) and not isinstance(exc, FileNotFoundError)
                and exc.errno is not None and exc.filename is not None):
            raise ModelError(f"{path}: cannot write it ({exc.strerror or exc}); give a path in "
                             "a writable folder") from None
        raise
    fsync_dir(path.parent)


def fsync_dir(folder) -> None:
    """Make a rename in ``folder`` durable (POSIX; a no-op where a folder
    cannot be opened or synced)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def readable_file(path, kind: str) -> Path:
    """``path`` if it names a regular file; ModelFileNotFound if nothing is
    there (asking for ``kind``), a ModelError if it is a folder, a FIFO or a
    device (reading one could block forever or read without end)."""
    from aerotether.errors import ModelFileNotFound

    path = Path(path)
    try:
        mode = path.stat().st_mode
    except FileNotFoundError:
        raise ModelFileNotFound(f"{path}: no such file; give the path of {kind} "
                                f"(from {Path.cwd()})") from None
    except OSError as exc:
        raise ModelError(f"{path}: cannot be read ({exc.strerror or exc}); give the path of "
                         f"{kind}") from None
    if stat.S_ISDIR(mode):
        raise ModelFileNotFound(f"{path}: is a directory; give the path of {kind} "
                                f"(from {Path.cwd()})")
    if not stat.S_ISREG(mode):
        what = "a FIFO (named pipe)" if stat.S_ISFIFO(mode) else "not a regular file"
        raise ModelError(f"{path}: is {what}, not a file; give the path of {kind}")
    return path
