"""Atomic file writes: a reader sees the old file or the new one, never half of one."""

from __future__ import annotations

import os
import stat
import tempfile
from pathlib import Path


def replace_atomically(path, write) -> Path:
    """Call ``write(tmp)`` to write a temporary file, fsync it and rename it to ``path``.

    The temporary file sits in the destination's directory (``os.replace`` is atomic
    only within one file system) and keeps ``path``'s suffix, so writers that choose a
    format by suffix work. If anything fails it is removed and ``path`` is left as it
    was. An existing file's permissions are kept.

    Parameters
    ----------
    path : str or os.PathLike
        Destination file; its directory must exist.
    write : callable
        ``write(tmp)`` writes the whole file at the path ``tmp`` (a str).

    Returns
    -------
    pathlib.Path
    """
    path = Path(path)
    directory = path.parent if str(path.parent) else Path(".")
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix or ".tmp",
                               dir=directory)
    os.close(fd)
    try:
        write(tmp)
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        # mkstemp makes the file 0600; keep the permissions a reader already relied on.
        try:
            mode = stat.S_IMODE(path.stat().st_mode)
        except FileNotFoundError:
            mode = 0o644
        os.chmod(tmp, mode)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    _fsync_directory(directory)
    return path


def write_bytes_atomic(path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (see :func:`replace_atomically`)."""
    return replace_atomically(path, lambda tmp: Path(tmp).write_bytes(data))


def _fsync_directory(directory: Path) -> None:
    # The rename is durable only once the directory entry is on disk (POSIX); Windows
    # cannot open directories, and there the rename is as durable as it gets.
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)
