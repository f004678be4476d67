"""Exceptions that the command line maps to exit statuses (see ``docs/interfaces.md``)."""

from __future__ import annotations


class InputError(Exception):
    """Invalid input: a scenario, an override, an infeasible LMI. Exit status 2.

    The message is one line that names the file and the field.
    """
