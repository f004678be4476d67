"""The few numba internals robtrack relies on, in one place, behind a tested version range.

The kernel is compiled once per variant (``literally`` arguments), and calling it through the
dispatcher re-resolves the literals every time (about 50 ms); the compiled overload's own entry
point does not. Finding that entry point, and asking the on-disk cache which variants it holds,
needs numba internals that are not public API. They live here so that a numba upgrade breaks
one module, caught by ``tests/test_numba_compat.py``, and pyproject.toml pins numba to the range
tested (:data:`TESTED_NUMBA`).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import Any

import numba

#: numba releases whose internals below were checked (lower inclusive, upper exclusive)
TESTED_NUMBA = ((0, 60), (0, 69))


def numba_version() -> tuple[int, int]:
    major, minor = numba.__version__.split(".")[:2]
    return int(major), int(minor)


def is_tested_version() -> bool:
    """Whether the installed numba lies in :data:`TESTED_NUMBA`."""
    low, high = TESTED_NUMBA
    return low <= numba_version() < high


def _literals(signature: tuple, count: int) -> tuple:
    return tuple(getattr(t, "literal_value", None) for t in signature[-count:])


def literal_entry_point(dispatcher: Any, literals: tuple) -> Callable | None:
    """The compiled entry point of the overload whose last arguments are these literals."""
    for signature, compiled in dispatcher.overloads.items():
        if _literals(signature, len(literals)) == tuple(literals):
            return compiled.entry_point
    return None


def _cached_signatures(dispatcher: Any) -> Iterator[tuple]:
    index = dispatcher._cache._cache_file._load_index()
    for key in index:
        yield key[0]


def cached_on_disk(dispatcher: Any, literals: tuple) -> bool:
    """Whether numba's on-disk cache holds the overload for these literals (best effort)."""
    try:
        return any(
            _literals(signature, len(literals)) == tuple(literals)
            for signature in _cached_signatures(dispatcher)
        )
    except Exception:
        return False
