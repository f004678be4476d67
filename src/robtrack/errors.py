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
