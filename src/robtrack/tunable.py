"""What ``robtrack tune`` may search: a scenario key's range (one statement, read by the laws'
and the observers' registry entries and by :mod:`robtrack.tuning`). Imports nothing heavy."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Tunable:
    """A scenario key of a law (``controller.<name>``) or of an observer (``observer.<name>``)
    that ``robtrack tune`` searches, with its range: ``log`` for gains, bandwidths and rates
    (their effect is multiplicative; the range then lies above 0), linear otherwise (a floor
    that may be 0); ``per_joint`` for a value per joint (the key takes the diagonal, as
    ``kp: [a, b]``)."""

    low: float
    high: float
    log: bool = True
    per_joint: bool = False
