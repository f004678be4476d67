"""robtrack's cache folder, and the check that it is the user's own before anything in it runs.

Two kinds of compiled code live under ``$ROBTRACK_CACHE_DIR`` (default ``~/.cache/robtrack``):
numba's cache of the kernel (``numba-<kernel code hash>/``, pickled index files and machine
code) and the serial chains' shared libraries (``chains/``). Loading either runs code, so
robtrack trusts the folder only as ssh trusts a key file: owned by the user and writable by no
one else. A folder that fails the check is refused with one line naming it (exit 2), before any
of its files is read. This module imports nothing heavy.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from robtrack.errors import InputError


def cache_base() -> Path:
    """robtrack's cache folder: ``$ROBTRACK_CACHE_DIR`` or ~/.cache/robtrack."""
    return Path(os.environ.get("ROBTRACK_CACHE_DIR") or Path.home() / ".cache" / "robtrack")


def check_private(folder: Path) -> None:
    """Refuse ``folder`` (InputError) if it exists and another user could write into it: not a
    folder, owned by someone else, or group- or world-writable. A missing folder passes."""
    try:
        info = folder.lstat()
    except FileNotFoundError:
        return
    except OSError as exc:
        raise InputError(f"cache folder {folder}: cannot inspect ({exc.strerror})") from None
    if stat.S_ISLNK(info.st_mode):
        # a link is followed only when its target passes too (the user may keep caches elsewhere)
        check_private(folder.resolve())
        return
    if not stat.S_ISDIR(info.st_mode):
        raise InputError(f"cache folder {folder}: not a folder")
    if hasattr(os, "getuid") and info.st_uid != os.getuid():
        raise InputError(f"cache folder {folder}: owned by another user; robtrack loads compiled "
                         "code only from a folder of the user's own")  # fmt: skip
    if info.st_mode & (stat.S_IWGRP | stat.S_IWOTH):
        raise InputError(f"cache folder {folder}: writable by other users (mode "
                         f"{stat.S_IMODE(info.st_mode):o}); robtrack loads compiled code only "
                         "from a folder no one else can write: chmod go-w it")  # fmt: skip


def create_private(folder: Path) -> None:
    """Make the cache folder and ``folder`` inside it, each missing one with mode 0700 whatever
    the umask (an existing folder is left as it is: :func:`check_private` judges it)."""
    for path in (cache_base(), folder):
        if path.exists() or path.is_symlink():
            continue
        try:
            path.mkdir(parents=True, exist_ok=True, mode=0o700)
            path.chmod(0o700)
        except OSError as exc:
            raise InputError(f"cache folder {path}: cannot create ({exc.strerror})") from None


def trusted_folder(*parts: str, create: bool = False) -> Path:
    """The cache subfolder ``parts`` after checking it and the cache folder; with ``create``,
    made first (mode 0700 whatever the umask, so that a umask of 002 cannot make robtrack's own
    folders group-writable and then refuse them)."""
    base = cache_base()
    folder = base.joinpath(*parts)
    if create:
        create_private(folder)
    check_private(base)
    check_private(folder)
    return folder
