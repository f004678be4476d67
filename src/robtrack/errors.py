"""Exceptions that the command line maps to exit statuses (see ``docs/interfaces.md``)."""

from __future__ import annotations


class InputError(Exception):
    """Invalid input: a scenario, an override, an infeasible LMI. Exit status 2.

    The message is one line that names the file and the field.
    """


def one_line(text: object) -> str:
    """``text`` as one printable line: control and other invisible characters (a newline in a
    file name, a carriage return, an escape sequence) are shown escaped (``\\n``, ``\\x1b``)."""
    import unicodedata

    def shown(c: str) -> str:
        if not unicodedata.category(c).startswith("C"):
            return c
        return {"\n": "\\n", "\r": "\\r", "\t": "\\t"}.get(c, f"\\x{ord(c):02x}" if ord(c) < 256
                                                            else f"\\u{ord(c):04x}")  # fmt: skip

    return "".join(shown(c) for c in str(text))


class DiskFullError(Exception):
    """No space left on the device of ``path`` (ENOSPC, or a quota): robtrack stops, keeps what
    it finished (nothing half-written is ever counted done), and says so in one line."""

    def __init__(self, path: str) -> None:
        super().__init__(path)
        self.path = path

    def __str__(self) -> str:
        return f"{self.path}: no space left on device"


#: ENOSPC and EDQUOT (Linux 28 and 122; read from errno where it has them)
def _full_errnos() -> set[int]:
    import errno

    return {getattr(errno, name) for name in ("ENOSPC", "EDQUOT") if hasattr(errno, name)}


def disk_full_path(exc: BaseException) -> str | None:
    """The path whose device is full, when ``exc`` (or an exception it was raised from) says
    the disk is full: an OSError with ENOSPC or EDQUOT (its file name, or "the disk" when it
    has none), or SQLite's "database or disk is full"; else None."""
    seen: set[int] = set()
    current: BaseException | None = exc
    while current is not None and id(current) not in seen:
        seen.add(id(current))
        if isinstance(current, DiskFullError):
            return current.path
        if isinstance(current, OSError) and current.errno in _full_errnos():
            return str(current.filename) if current.filename is not None else "the disk"
        if "database or disk is full" in str(current):
            return "the tuning study's storage (study.db)"
        current = current.__cause__ or current.__context__
    return None
