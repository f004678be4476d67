"""The row of numbers a compiled run summary fills (``csrc/summary.c``), declared once.

The batch evaluation (:mod:`robtrack.evaluation`) runs many runs in one compiled call and gets
back one float64 row per run; this module is the row's only statement. Its columns, in order,
become the ``R_<NAME>`` offsets of the C unit (:func:`defines`) and the slices Python reads the
rows by (:func:`columns`), so the two cannot disagree. A column is one number or one per joint
(``"n"``) or a fixed count. The verdict codes are :data:`VERDICTS`' indices.
"""

from __future__ import annotations

from functools import cache

from robtrack.drift import HORIZON_CHECKS, MAX_WINDOWS, QUANTITIES
from robtrack.scenario.simulation import MAX_DRIFT_HORIZONS

#: the drift verdicts, by the code the compiled summary writes (−1: not judged, left out)
VERDICTS = ("undetermined", "settled", "drifting", "borderline", "diverged")
#: the shorter horizons (``output.drift_horizons``) a row holds: as many as a scenario may ask
MAX_HORIZONS = MAX_DRIFT_HORIZONS

#: (name, width): width "n" is one column per joint
_COLUMNS: tuple[tuple[str, int | str], ...] = (
    ("steps", 1),  # RK4 steps done
    ("reason", 1),  # the divergence code (robtrack.compiled.kernel.DIVERGENCE_REASONS)
    ("records", 1),  # samples recorded
    ("switches", 1),  # load switches reached
    ("final_window_s", 1),
    ("max_abs_error_final", "n"),
    ("rms_error", "n"),
    ("rms_error_final", "n"),
    ("rms_error_transient", "n"),
    ("peak_torque", "n"),
    ("rms_torque", "n"),
    ("torque_range", "n"),
    ("torque_range_after_transient", "n"),
    ("torque_variation_rate", "n"),
    ("velocity_estimate_error_rms", "n"),
    ("best_window_error", 1),
    ("best_window_end", 1),
    ("final_estimate", 1),
    ("estimate_slope_final", 1),
    # the samples the chattering periodogram covers, [start, stop) (Python's FFT reads them)
    ("steady_start", 1),
    ("steady_stop", 1),
    ("steady_span", 2),  # the times [s] of its first and last sample
    ("wall_time_s", 1),  # the run's kernel time (its integration, not its summary)
    ("drift_verdict", 1),
    ("drift_checks", len(HORIZON_CHECKS)),
    ("drift_windows", 1),
    ("drift_window_s", 1),
    ("drift_rates", len(QUANTITIES)),
    ("drift_growing", len(QUANTITIES)),  # 1.0 where that envelope grows
    ("drift_mids", MAX_WINDOWS),
    ("drift_envelopes", len(QUANTITIES) * MAX_WINDOWS),  # by quantity, then window
    ("verdict_at", MAX_HORIZONS),  # at the settings' horizons, in their order
    # the last sample, for the divergence's description
    ("last_q", "n"),
    ("last_e", "n"),
    ("last_tau", "n"),
    ("last_estimate", 1),
)

#: a run's summary settings, a float64 row each: final window [s], transient [s], the number of
#: horizons, then the horizons [s], sorted and distinct
SETTINGS_WIDTH = 3 + MAX_HORIZONS


@cache
def columns(n: int) -> dict[str, slice]:
    """Each column's slice of a row, for an ``n``-joint arm."""
    found, offset = {}, 0
    for name, width in _COLUMNS:
        size = n if width == "n" else int(width)
        found[name] = slice(offset, offset + size)
        offset += size
    return found


def width(n: int) -> int:
    """A row's length for an ``n``-joint arm."""
    return max(s.stop for s in columns(n).values())


def defines(n: int) -> dict[str, int]:
    """The offsets as the C unit's ``R_<NAME>`` numbers, the row's width and the verdict codes."""
    numbers = {f"R_{name.upper()}": s.start for name, s in columns(n).items()}
    numbers["R_WIDTH"] = width(n)
    numbers["R_MAX_WINDOWS"] = MAX_WINDOWS
    numbers["R_MAX_HORIZONS"] = MAX_HORIZONS
    numbers["R_QUANTITIES"] = len(QUANTITIES)
    numbers.update({f"V_{v.upper()}": code for code, v in enumerate(VERDICTS)})
    return numbers
