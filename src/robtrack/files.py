"""Reading files robtrack does not trust (scenarios, sweeps, robot descriptions): regular files
only, bounded in size, errors that name the file and never quote it. Imports nothing heavy."""

from __future__ import annotations

import os
import stat
from pathlib import Path

from robtrack.errors import InputError


def read_regular_file(path: str | Path, max_bytes: int, limit_key: str | None = None) -> str:
    """The UTF-8 text of the regular file ``path`` of at most ``max_bytes`` bytes.

    The file is opened without blocking (a FIFO cannot hang robtrack) and checked through the
    open descriptor, so what is checked is what is read. ``limit_key`` names the setting that
    raises the size limit, for the error line.
    """
    path = Path(path)
    raise_with = f" ({limit_key})" if limit_key else ""
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except FileNotFoundError:
        raise InputError(f"{path}: file not found") from None
    except OSError as exc:
        raise InputError(f"{path}: cannot read ({exc.strerror})") from None
    # checked on the descriptor before it becomes a file object (io refuses a folder's with an
    # IsADirectoryError that names the descriptor, not the file)
    info = os.fstat(fd)
    if not stat.S_ISREG(info.st_mode):
        os.close(fd)
        what = " (a folder)" if stat.S_ISDIR(info.st_mode) else ""
        raise InputError(f"{path}: not a regular file{what}")
    with os.fdopen(fd, "rb") as f:
        if info.st_size > max_bytes:
            raise InputError(
                f"{path}: {info.st_size} bytes, over the limit of {max_bytes}{raise_with}"
            )
        try:
            data = f.read(max_bytes + 1)
        except OSError as exc:
            raise InputError(f"{path}: cannot read ({exc.strerror})") from None
    if len(data) > max_bytes:
        raise InputError(f"{path}: over the limit of {max_bytes} bytes{raise_with}")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(f"{path}: not UTF-8 text (byte {exc.start})") from None
