"""What one tuning study searches: the keys, their ranges, the scenario's own point among them.

A law's registry entry declares its tunable keys (``ControllerSpec.tunables``); a law that runs
on the observer's velocity (``uses_observer``) also searches the observer's
(``ObserverSpec.tunables``: the high-gain observer's ε, as ADRC searches its ESO's bandwidth).
The space is keyed by scenario path (``controller.kp``, ``observer.eps``); each key is one Optuna
parameter, or one per joint (``kp_1``, ``kp_2``; a controller key's parameter is its bare name,
another section's keeps its path: ``observer.eps``).

The scenario's own values are the study's first trial (:func:`start_point`), so a tuned law is
never worse on its training runs than the file it was given. A declared range is widened to
hold them (:func:`study_ranges`): the ranges a study searches are part of its settings. A
study may push a range's end out while its incumbent sits there (:func:`widened_ranges`), a
bounded number of times, so that a declared range does not decide where the search stops.
Imports nothing heavy.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any

from robtrack.tunable import Tunable

#: an incumbent this close to a range's end, as a fraction of the range on its scale, is
#: "limited by its range": the search may have wanted to go further
BOUND_FRACTION = 0.05

Ranges = dict[str, tuple[float, float]]


def search_space(law: str, observer: str | None) -> dict[str, Tunable]:
    """Scenario path → :class:`Tunable` of what tuning ``law`` searches with ``observer``."""
    from robtrack.controllers import CONTROLLERS
    from robtrack.observers import OBSERVERS

    spec = CONTROLLERS[law]
    space = {f"controller.{key}": tunable for key, tunable in spec.tunables.items()}
    if spec.uses_observer and observer in OBSERVERS:
        space |= {f"observer.{key}": t for key, t in OBSERVERS[observer].tunables.items()}
    return space


def parameter_base(path: str) -> str:
    """The Optuna parameter name of a scenario path (a controller key's bare name)."""
    section, _, key = path.partition(".")
    return key if section == "controller" else path


def parameter_names(space: Mapping[str, Tunable], n: int) -> dict[str, list[str]]:
    """Scenario path → its parameters' names (one per joint for a per-joint key)."""
    names = {}
    for path, tunable in space.items():
        base = parameter_base(path)
        names[path] = [f"{base}_{j + 1}" for j in range(n)] if tunable.per_joint else [base]
    return names


def parameters(space: Mapping[str, Tunable], n: int) -> dict[str, Tunable]:
    """Each parameter's name → the :class:`Tunable` it belongs to."""
    return {name: space[path] for path, names in parameter_names(space, n).items()
            for name in names}  # fmt: skip


def suggested_values(
    suggest: Callable[[str, float, float, bool], float],
    space: Mapping[str, Tunable],
    n: int,
    ranges: Mapping[str, tuple[float, float]] | None = None,
) -> dict[str, Any]:
    """Scenario path → value, each parameter drawn by ``suggest(name, low, high, log)`` over its
    range (``ranges``, by parameter name, or the declared one); a per-joint key's draws as a
    list."""
    values: dict[str, Any] = {}
    for path, names in parameter_names(space, n).items():
        tunable = space[path]
        drawn = []
        for name in names:
            low, high = (ranges or {}).get(name, (tunable.low, tunable.high))
            drawn.append(suggest(name, low, high, tunable.log))
        values[path] = drawn if tunable.per_joint else drawn[0]
    return values


def _section_value(scenario: Any, path: str) -> Any:
    section, _, key = path.partition(".")
    return getattr(getattr(scenario, section), key, None)


def _diagonal(value: Any, n: int) -> list[float] | None:
    """A per-joint key's value as n numbers: a scalar (× I), a diagonal, a diagonal matrix, or
    ``identity``; None for a matrix with off-diagonal terms (not a point of the search)."""
    import numpy as np

    if isinstance(value, str):
        return [1.0] * n if value == "identity" else None
    array = np.asarray(value, dtype=float)
    if array.ndim == 0:
        return [float(array)] * n
    if array.shape == (n,):
        return [float(v) for v in array]
    if array.shape == (n, n) and np.count_nonzero(array - np.diag(np.diag(array))) == 0:
        return [float(v) for v in np.diag(array)]
    return None


def start_point(scenario: Any, space: Mapping[str, Tunable], n: int) -> dict[str, float] | None:
    """The scenario's own values as the study's parameters (name → value), or None when one
    cannot be a point of the search: a full matrix gain, an unset value, a value a log scale
    cannot hold (≤ 0) or one that is not finite."""
    point: dict[str, float] = {}
    for path, names in parameter_names(space, n).items():
        tunable = space[path]
        value = _section_value(scenario, path)
        if value is None:
            return None
        values = _diagonal(value, n) if tunable.per_joint else [value]
        if values is None or any(not isinstance(v, int | float) or isinstance(v, bool)
                                 for v in values):  # fmt: skip
            return None
        for name, v in zip(names, values, strict=True):
            if not math.isfinite(v) or (tunable.log and v <= 0):
                return None
            point[name] = float(v)
    return point


def study_ranges(space: Mapping[str, Tunable], n: int,
                 start: Mapping[str, float] | None) -> Ranges:  # fmt: skip
    """Each parameter's range: the declared one, widened to hold the start point."""
    ranges: Ranges = {}
    for name, tunable in parameters(space, n).items():
        low, high = tunable.low, tunable.high
        if start is not None and name in start:
            low, high = min(low, start[name]), max(high, start[name])
        ranges[name] = (float(low), float(high))
    return ranges


def near_bound(value: float, low: float, high: float, log: bool) -> str | None:
    """``"low"`` or ``"high"`` when ``value`` lies within :data:`BOUND_FRACTION` of that end of
    ``[low, high]`` on its scale, else None."""
    if log:
        value, low, high = math.log(value), math.log(low), math.log(high)
    width = high - low
    if width <= 0:
        return None
    if value - low <= BOUND_FRACTION * width:
        return "low"
    if high - value <= BOUND_FRACTION * width:
        return "high"
    return None


def limited_by_range(params: Mapping[str, float], space: Mapping[str, Tunable], n: int,
                     ranges: Mapping[str, tuple[float, float]]) -> dict[str, str]:  # fmt: skip
    """The parameters of ``params`` (an incumbent) that sit at an end of their range: name →
    ``"low"`` or ``"high"``. A linear range's low end at 0 is a floor, not a limit."""
    found = {}
    for name, tunable in parameters(space, n).items():
        low, high = ranges[name]
        side = near_bound(params[name], low, high, tunable.log)
        if side is not None and not (side == "low" and not tunable.log and low == 0.0):
            found[name] = side
    return found


#: one widening pushes a range's end out by this factor on a log scale (a power of 2: the ends
#: stay exact), by the declared width on a linear one
WIDEN_FACTOR = 4.0


def widened_range(low: float, high: float, log: bool, lower: int,
                  higher: int) -> tuple[float, float]:  # fmt: skip
    """``[low, high]`` with its low end pushed out ``lower`` times and its high end ``higher``
    times (:data:`WIDEN_FACTOR`); a linear range's low end at 0 is a floor and stays."""
    if log:
        return low / WIDEN_FACTOR**lower, high * WIDEN_FACTOR**higher
    width = high - low
    return (low if low == 0.0 else low - lower * width), high + higher * width


def widenings(value: tuple[float, float], base: tuple[float, float], log: bool,
              most: int) -> tuple[int, int] | None:  # fmt: skip
    """The (low, high) widening counts, each at most ``most``, that make ``base`` into
    ``value``; None when none does (a range no study of these settings asks with)."""
    for lower in range(most + 1):
        for higher in range(most + 1):
            if widened_range(*base, log, lower, higher) == tuple(value):
                return lower, higher
    return None


def widened_ranges(space: Mapping[str, Tunable], n: int, base: Mapping[str, tuple[float, float]],
                   last: Mapping[str, tuple[float, float]] | None,
                   incumbent: Mapping[str, float] | None, most: int) -> Ranges:  # fmt: skip
    """The ranges the next trial is asked with: those of the ``last`` trial told (``base``
    before any), each end pushed out once more where the ``incumbent`` (the best feasible
    trial's parameters) sits at it (:func:`near_bound`) and it was pushed out fewer than
    ``most`` times. A function of the trials told, so a resumed study asks as the uninterrupted
    one did."""
    ranges: Ranges = {}
    for name, tunable in parameters(space, n).items():
        counts = (0, 0) if last is None or name not in last else widenings(
            last[name], base[name], tunable.log, most)  # fmt: skip
        lower, higher = counts if counts is not None else (0, 0)
        if incumbent is not None and name in incumbent:
            low, high = widened_range(*base[name], tunable.log, lower, higher)
            side = near_bound(incumbent[name], low, high, tunable.log)
            floor = not tunable.log and base[name][0] == 0.0
            if side == "low" and lower < most and not floor:
                lower += 1
            elif side == "high" and higher < most:
                higher += 1
        ranges[name] = widened_range(*base[name], tunable.log, lower, higher)
    return ranges
