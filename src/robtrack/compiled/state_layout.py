"""The closed-loop state x = [q, q̇, the observer's states, the controller's states] of an
observer and a law: its segments, size and slices (from :data:`robtrack.compiled.abi.PLANT_STATE`
and the states the observer's and the controller's registry entries declare)."""

from __future__ import annotations

from typing import Any

from robtrack.compiled.abi import PLANT_STATE, Segment, segment_size
from robtrack.controllers import CONTROLLERS
from robtrack.observers import OBSERVERS


def state_segments(observer: str, controller: str) -> tuple[Segment, ...]:
    """The closed-loop state's segments for this observer and controller type, in order."""
    return PLANT_STATE + OBSERVERS[observer].states + CONTROLLERS[controller].states


def controller_state_size(spec: Any, n: int, m: int) -> int:
    """Length of one controller's (or observer's) own states."""
    return sum(segment_size(s.size, n, m) for s in spec.states)


def state_size(n: int, m: int, observer: str, controller: str) -> int:
    """Length of the closed-loop state."""
    return sum(segment_size(s.size, n, m) for s in state_segments(observer, controller))


def state_slices(n: int, m: int, observer: str, controller: str) -> dict[str, slice]:
    """Each state segment's slice of x, by name."""
    slices, offset = {}, 0
    for segment in state_segments(observer, controller):
        size = segment_size(segment.size, n, m)
        slices[segment.name] = slice(offset, offset + size)
        offset += size
    return slices
